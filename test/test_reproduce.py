"""``reproduce --quick`` end to end: figures, numbers, report, and resuming from the cache."""

import json

from pref_learning_ros.cli import main
import pytest

pytest.importorskip('matplotlib')
QUICK = ['reproduce', '--quick', '--quiet', '--jobs', '1', '--env', 'mobile-s']


def test_reproduce_quick_end_to_end_and_resume(tmp_path, capsys):
    out = tmp_path / 'rep'
    assert main(QUICK + ['--out', str(out)]) == 0
    assert 'mobile-s: final mean path error' in capsys.readouterr().out
    for f in ('fig3_mobile-s.png', 'fig4_mobile-s.png', 'fig5_mobile-s.png'):
        assert (out / f).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    report = (out / 'report.md').read_text()
    assert '| k | Regret mean |' in report and 'Pearson r' in report
    first = json.loads((out / 'results.json').read_text())
    env = first['environments']['mobile-s']
    assert len(env['p_path_error']) == 3
    assert len(env['summary']['entropy']['path_error']['mean']) == 3

    # an interrupted run: one chunk lost, another torn mid-write; both are recomputed
    chunks = sorted((out / 'cache').glob('*.json'))
    assert len(chunks) == 4                                  # 2 methods x 2 chunks of 3 runs
    chunks[0].unlink()
    chunks[1].write_text('[{"run": ')
    assert main(QUICK + ['--out', str(out)]) == 0
    again = json.loads((out / 'results.json').read_text())
    for m in ('regret', 'entropy'):
        assert (again['environments']['mobile-s']['summary'][m]
                == env['summary'][m])
