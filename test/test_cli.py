"""The pref-learning command line: determinism, the JSON layout, exit codes."""

import json
import subprocess
import sys

from pref_learning_ros.cli import main
import pytest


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
    (['plan', '--weights', '1,2,3'], 'must have 19 entries'),
    (['plan', '--weights', ','.join(['1'] * 18 + ['nan'])], 'NaN or infinite'),
    (['plan', '--weights', 'one,two'], 'must be numbers'),
    (['simulate', '--start-goal', '7', '--runs', '1'], 'start-goal pair 7 does not exist'),
])
def test_bad_input_exits_2_with_a_message(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_argument_errors_exit_2():
    with pytest.raises(SystemExit) as exc:
        main(['simulate', '--runs', '0'])
    assert exc.value.code == 2


def test_malformed_scenario_file_exit_code(tmp_path):
    f = tmp_path / 's.yaml'
    f.write_text('name: x\ngrid: {width: 3, height: 3, cell_size: 1}\n')
    proc = subprocess.run([sys.executable, '-m', 'pref_learning_ros', 'check', '--scenario',
                           str(f)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "missing key 'areas'" in proc.stderr


def test_plan_prints_the_optimal_path(capsys):
    w = ','.join(['0.1'] * 18 + ['1'])
    assert main(['plan', '--weights', w, '--start-goal', '1']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['poses'][0][:2] == [15.0, 375.0]          # centre of cell (0, 12), 30 m cells
    assert out['cost'] > 0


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
    assert main(['compare', files[0], str(tmp_path / 'missing.json')]) == 2


def test_driver_scenarios_through_the_cli(capsys):
    assert main(['check', '--scenario', 'driver']) == 0
    assert 'reward task, d = 4 (lane, speed, heading, collision)' in capsys.readouterr().out
    assert main(['check', '--scenario', 'extended-driver']) == 0
    assert 'd = 10' in capsys.readouterr().out
    assert main(['plan', '--scenario', 'driver', '--weights', '1,2,3']) == 2
    assert 'must have 4 entries' in capsys.readouterr().err
    assert main(['bank', 'build', '--scenario', 'mobile-s', '--quiet']) == 0
    assert 'no bank to build' in capsys.readouterr().out
