"""The pref-learning command line: determinism, the JSON layout, exit codes, conventions."""

import argparse
import json
import pathlib
import subprocess
import sys

from pref_learning_ros import cli
from pref_learning_ros.cli import DEFAULT_JOBS, EXIT_FAILURE, EXIT_INPUT, EXIT_USAGE, main
from pref_learning_ros.core.bank import REGRET_FORMS
from pref_learning_ros.core.methods import ALL_METHODS
from pref_learning_ros.core.users import USER_MODELS
import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
W19 = ','.join(['0.1'] * 18 + ['1'])


def test_simulate_writes_the_same_file_for_the_same_seed(tmp_path):
    outs = []
    for k in range(2):
        out = tmp_path / f'r{k}.json'
        assert main(['simulate', '--runs', '4', '--iterations', '3', '--seed', '3', '--quiet',
                     '--out', str(out)]) == 0
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    res = json.loads(outs[0])
    s = res['summary']
    assert s['iterations'] == [1, 2, 3]
    for metric in ('path_error', 'weight_error', 'easiness'):
        assert set(s[metric]) == {'mean', 'median', 'q25', 'q75'}
        assert len(s[metric]['mean']) == 3
    run = res['runs'][0]
    assert len(run['true_weights']) == 19 and len(run['queries']) == 3
    assert set(run['answers']) <= {'A', 'B'} and len(run['path_error']) == 3
    other = tmp_path / 'other.json'
    main(['simulate', '--runs', '4', '--iterations', '3', '--seed', '4', '--quiet',
          '--out', str(other)])
    assert other.read_bytes() != outs[0]


def test_parallel_jobs_give_the_same_result(tmp_path):
    a, b = tmp_path / 'a.json', tmp_path / 'b.json'
    args = ['simulate', '--runs', '6', '--iterations', '2', '--quiet']
    main(args + ['--out', str(a)])
    main(args + ['--jobs', '2', '--out', str(b)])
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize('argv, message', [
    (['simulate', '--scenario', 'no-such-place', '--runs', '1'], 'unknown scenario'),
    (['simulate', '--scenario', '/no/such/file.yaml', '--runs', '1'], 'does not exist'),
    (['plan', '1,2,3'], 'must have 19 entries'),
    (['plan', '--weights', '1,2,3'], 'must have 19 entries'),
    (['plan', ','.join(['1'] * 18 + ['nan'])], 'NaN or infinite'),
    (['plan', 'one,two'], 'must be numbers'),
    (['plan', ','.join(['0'] * 19)], 'must not be all zero'),
    (['plan', W19, '--start-goal', '5'], 'start-goal pair 5 does not exist'),
    (['simulate', '--start-goal', '7', '--runs', '1'], 'start-goal pair 7 does not exist'),
    (['check', 'no-such-place'], 'unknown scenario'),
    (['bank', 'build', 'mobile-s', 'no-such-place'], 'unknown scenario'),
    (['compare', '/no/such/a.json', '/no/such/b.json'], 'cannot read result file'),
    (['reproduce', '--env', 'no-such-place', '--dry-run'], "cannot reproduce 'no-such-place'"),
    (['render', '--query', '3', '--out', '/no/such/folder/x.png'], 'folder /no/such/folder'),
])
def test_bad_input_exits_3_with_a_message(argv, message, capsys):
    assert main(argv) == EXIT_INPUT == 3
    err = capsys.readouterr().err
    assert err.startswith('pref-learning: error: ') and message in err
    assert err.count('\n') == 1                              # one line, no traceback


@pytest.mark.parametrize('argv, message', [
    (['simulate', '--runs', '0'], '--runs must be >= 1'),
    (['simulate', '--method', 'no-such-method'], 'invalid choice'),
    (['simulate', '--jobs', '-1'], '--jobs must be >= 0'),
    (['bank', 'build', 'mobile-s', '--jobs', '-2'], '--jobs must be >= 0'),
    (['check'], 'FILE is required'),
    (['check', 'mobile-s', '--scenario', 'driver'], 'give FILE once'),
    (['plan'], 'WEIGHTS is required'),
    (['plan', W19, '--weights', W19], 'give WEIGHTS once'),
    (['bank', 'build'], 'give at least one SCENARIO'),
    (['compare', 'only-one.json'], 'the following arguments are required: SECOND'),
    (['reproduce', '--jobs', '-1'], '--jobs must be >= 0'),
    (['render', '--query', '3'], 'the following arguments are required: --out'),
])
def test_usage_errors_exit_2_with_the_subcommand_usage(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == EXIT_USAGE == 2
    err = capsys.readouterr().err
    assert message in err and err.startswith(f'usage: pref-learning {argv[0]}')


def test_an_unexpected_failure_exits_1_with_a_traceback():
    code = ('import sys\n'
            'from pref_learning_ros import cli\n'
            'def broken(args):\n'
            '    raise RuntimeError("a bug")\n'
            'cli.cmd_scenarios = broken\n'
            'sys.exit(cli.main(["scenarios"]))\n')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert proc.returncode == EXIT_FAILURE == 1
    assert 'Traceback' in proc.stderr and 'RuntimeError: a bug' in proc.stderr


def test_a_missing_output_folder_fails_before_the_run(tmp_path, capsys):
    out = tmp_path / 'no' / 'such' / 'r.json'
    assert main(['simulate', '--runs', '1', '--iterations', '1', '--quiet',
                 '--out', str(out)]) == EXIT_INPUT
    captured = capsys.readouterr()
    assert 'folder' in captured.err and 'does not exist' in captured.err
    assert captured.out == '' and not (tmp_path / 'no').exists()    # nothing ran


def test_exit_codes_are_documented_in_help_and_docs(capsys):
    with pytest.raises(SystemExit):
        main(['--help'])
    out = capsys.readouterr().out
    doc = (ROOT / 'docs' / 'cli.md').read_text()
    for code in (0, EXIT_FAILURE, EXIT_USAGE, EXIT_INPUT):
        assert f'\n  {code}  ' in out
        assert f'| {code} |' in doc
    assert f'default {DEFAULT_JOBS}' in out and f'`--jobs` default is {DEFAULT_JOBS}' in doc


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield sub
                yield from _subparsers(sub)


def _option(parser, flag):
    return next((a for a in parser._actions if flag in a.option_strings), None)


def test_choice_lists_and_jobs_default_come_from_the_constants():
    ap = cli.build_parser()
    subs = {sp.prog.split(' ', 1)[1]: sp for sp in _subparsers(ap)}
    sim = subs['simulate']
    assert tuple(_option(sim, '--method').choices) == ALL_METHODS
    assert tuple(_option(sim, '--form').choices) == REGRET_FORMS
    assert tuple(_option(sim, '--user-model').choices) == USER_MODELS
    with_jobs = [name for name, sp in subs.items() if _option(sp, '--jobs')]
    assert sorted(with_jobs) == ['bank build', 'reproduce', 'simulate']
    assert {_option(subs[n], '--jobs').default for n in with_jobs} == {DEFAULT_JOBS}


def test_malformed_scenario_file_exit_code(tmp_path):
    f = tmp_path / 's.yaml'
    f.write_text('name: x\ngrid: {width: 3, height: 3, cell_size: 1}\n')
    for argv in (['check', str(f)], ['check', '--scenario', str(f)]):   # new and old spelling
        proc = subprocess.run([sys.executable, '-m', 'pref_learning_ros', *argv],
                              capture_output=True, text=True)
        assert proc.returncode == EXIT_INPUT
        assert "missing key 'areas'" in proc.stderr


def test_plan_prints_the_optimal_path(capsys):
    assert main(['plan', W19, '--start-goal', '1']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['poses'][0][:2] == [15.0, 375.0]          # centre of cell (0, 12), 30 m cells
    assert out['cost'] > 0
    # the same weights space-separated, and in the old --weights spelling: the same answer
    assert main(['plan', *W19.split(','), '--start-goal', '1']) == 0
    assert json.loads(capsys.readouterr().out) == out
    assert main(['plan', '--weights', W19, '--start-goal', '1']) == 0
    assert json.loads(capsys.readouterr().out) == out


def test_compare_two_result_files(tmp_path, capsys):
    files = []
    for method in ('regret', 'random'):
        f = tmp_path / f'{method}.json'
        main(['simulate', '--method', method, '--runs', '6', '--iterations', '2', '--quiet',
              '--out', str(f)])
        files.append(str(f))
    capsys.readouterr()
    assert main(['compare', *files]) == 0
    out = capsys.readouterr().out
    assert 'regret (6 runs) vs random (6 runs)' in out and 'p = ' in out
    assert main(['compare', files[0], str(tmp_path / 'missing.json')]) == EXIT_INPUT
    torn = tmp_path / 'torn.json'
    torn.write_text('{"runs": [')
    assert main(['compare', files[0], str(torn)]) == EXIT_INPUT
    other = tmp_path / 'other.json'
    other.write_text('{"runs": [{"path_error": [0.1, 0.2]}]}')          # no config
    assert main(['compare', files[0], str(other)]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert 'cannot read result file' in err and 'is not a simulate result file' in err


def test_driver_scenarios_through_the_cli(capsys):
    assert main(['check', 'driver']) == 0
    assert 'reward task, d = 4 (lane, speed, heading, collision)' in capsys.readouterr().out
    assert main(['check', '--scenario', 'extended-driver']) == 0
    assert 'd = 10' in capsys.readouterr().out
    assert main(['plan', '1,2,3', '--scenario', 'driver']) == EXIT_INPUT
    assert 'must have 4 entries' in capsys.readouterr().err
    assert main(['bank', 'build', 'mobile-s', '--quiet']) == 0
    assert 'no bank to build' in capsys.readouterr().out
    assert main(['bank', 'build', '--scenario', 'mobile-s', '--quiet']) == 0      # old spelling
    assert 'no bank to build' in capsys.readouterr().out
