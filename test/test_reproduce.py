"""``reproduce --quick`` end to end: figures, numbers, report, and resuming from the cache."""

import json

from pref_learning_ros.cli import main
from pref_learning_ros.core.methods import DEFAULT_METHOD
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.errors import ScenarioError
from pref_learning_ros.experiments.learner_study import run_study
from pref_learning_ros.experiments.reproduce import reproduce
from pref_learning_ros.experiments.simulation import run_records, SimulationConfig, summarise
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
    # the spec §10 table: every item that Mobile-S alone can answer, each with a verdict
    assert "## The paper's numbers beside ours" in report
    for item in ('| 1 |', '| 6 |', '| 13 |', '| 14 |', '| 18 |', '| 21 |', '| 22 |'):
        assert item in report
    assert '| 6 | Mobile: areas / d / start–goal pairs' in report and '/ 19 / 3 /' in report
    first = json.loads((out / 'results.json').read_text())
    env = first['environments']['mobile-s']
    assert len(env['p_path_error']) == 3
    assert len(env['summary']['entropy']['path_error']['mean']) == 3
    # the chunked, cached orchestration gives what the plain simulation API gives for the runs
    scen = load_scenario('mobile-s')
    direct = run_records(scen, SimulationConfig(method='regret', runs=6, iterations=3, seed=0),
                         range(6))
    assert env['summary']['regret'] == json.loads(json.dumps(summarise(direct, 3)))
    assert env['setup']['area_features'] == 18 and env['setup']['start_goal_pairs'] == 3

    # an interrupted run: one chunk lost, another torn mid-write; both are recomputed
    chunks = sorted(list((out / 'cache').glob('mobile-s-regret-*.json'))
                    + list((out / 'cache').glob('mobile-s-entropy-*.json')))
    assert len(chunks) == 4                                  # 2 methods x 2 chunks of 3 runs
    assert len(list((out / 'cache').glob('mobile-s-generalisation-*.json'))) == 1
    chunks[0].unlink()
    chunks[1].write_text('[{"run": ')
    assert main(QUICK + ['--out', str(out)]) == 0
    again = json.loads((out / 'results.json').read_text())
    for m in ('regret', 'entropy'):
        assert (again['environments']['mobile-s']['summary'][m]
                == env['summary'][m])


def test_reproduce_quick_with_ablations(tmp_path):
    out = tmp_path / 'rep'
    study = tmp_path / 'study'
    run_study(['mobile-s'], study, runs=2, methods=['regret', DEFAULT_METHOD],
              log=lambda s: None)
    assert main(QUICK + ['--out', str(out)]) == 0
    plain = {f: (out / f).read_bytes() for f in ('results.json', 'report.md')}
    assert not (out / 'ablations.json').exists() and not (out / 'ablations.md').exists()
    assert main(QUICK + ['--out', str(out), '--ablations',
                         '--study', str(study / 'results.json')]) == 0
    # the paper's part is the same file with or without the ablations
    assert {f: (out / f).read_bytes() for f in plain} == plain
    abl = json.loads((out / 'ablations.json').read_text())
    env = abl['environments']['mobile-s']
    assert abl['config'] == json.loads(plain['results.json'])['config']
    assert set(env['ablations']) == set(env['seconds']) == {'sample-regret', 'regret-literal',
                                                            'random'}
    for label, a in env['ablations'].items():
        assert len(a['path_error']['mean']) == 3 and len(a['p_vs_regret']) == 3
        assert all(0.0 <= p <= 1.0 for p in a['p_vs_regret'])
        assert 0.5 <= a['easiness_mean'] <= 1.0
    assert env['figure'] == 'ablations_mobile-s.png'
    assert (out / env['figure']).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    report = (out / 'ablations.md').read_text()
    for label in ('## mobile-s', '| regret |', '| entropy |', '| sample-regret |',
                  '| regret-literal |', '| random |', 'The ablations took',
                  '![ablations_mobile-s.png](ablations_mobile-s.png)'):
        assert label in report
    # the learner study's tables, read from its results.json, with their headings demoted
    for label in ('## Learner study (issues 12 and 23)', "### The default against the paper's",
                  f'### The stop of `{DEFAULT_METHOD}`', f'| logistic T=1 | `{DEFAULT_METHOD}` |'):
        assert label in report
    assert 'sample-regret' not in (out / 'report.md').read_text()
    assert main(QUICK + ['--out', str(out), '--ablations',
                         '--study', str(tmp_path / 'none.json')]) == 0
    assert 'No learner study results at' in (out / 'ablations.md').read_text()


def test_reproduce_refuses_an_unknown_environment_before_writing(tmp_path):
    out = tmp_path / 'rep'
    with pytest.raises(ScenarioError, match="cannot reproduce 'lattice-demo'"):
        reproduce(out, quick=True, envs=['mobile-s', 'lattice-demo'])
    assert not out.exists()
