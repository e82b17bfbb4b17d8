"""``pref-learning render`` and the PNG drawing: queries and learned paths, bad input refused."""

import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np
from pref_learning_ros.cli import EXIT_INPUT, main
from pref_learning_ros.display.render import render_query
from pref_learning_ros.display.scene import COLOURS
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.environments.driver.planner import DriverPlanner
import pytest


def _has_colour(png, hex_colour, tol=0.03):
    img = mpimg.imread(png)[..., :3]
    rgb = np.array([int(hex_colour[k:k + 2], 16) / 255 for k in (1, 3, 5)])
    return int(np.sum(np.all(np.abs(img - rgb) < tol, axis=-1)))


def test_render_a_session_query_draws_both_paths(tmp_path, capsys):
    out = tmp_path / 'q.png'
    assert main(['render', '--query', '2', '--seed', '0', '--run', '0', '--out', str(out)]) == 0
    assert capsys.readouterr().out.strip() == f'wrote {out}'
    assert _has_colour(out, COLOURS['A']) > 200 and _has_colour(out, COLOURS['B']) > 200


def test_render_learned_path_and_weights_pair(tmp_path):
    scen = load_scenario('mobile-s')
    w = ','.join(['0.1'] * (scen.dim - 1) + ['1'])
    v = ','.join(['-0.5'] + ['0.1'] * (scen.dim - 2) + ['1'])
    learned, pair = tmp_path / 'l.png', tmp_path / 'p.png'
    assert main(['render', '--learned', '2', '--run', '1', '--out', str(learned)]) == 0
    assert _has_colour(learned, COLOURS['learned']) > 200
    assert _has_colour(learned, COLOURS['A']) == 0
    assert main(['render', '--weights', w, f'--versus={v}', '--start-goal', '2',
                 '--out', str(pair)]) == 0
    assert _has_colour(pair, COLOURS['A']) > 200


def test_render_driver_query_has_the_other_car(tmp_path):
    scen = load_scenario('driver')
    planner = DriverPlanner(scen.env, None, starts=1)
    pa, pb = planner.paths_of(np.random.default_rng(0).uniform(-1, 1, (2, 10)))
    out = render_query(scen, pa, pb, str(tmp_path / 'd.png'))
    for key in ('A', 'B', 'other'):
        assert _has_colour(out, COLOURS[key]) > 50, key


@pytest.mark.parametrize('argv, why', [
    (['--query', '1', '--weights', '1'], 'exactly one of'),
    ([], 'exactly one of'),
    (['--versus', '1', '--learned', '1'], '--versus needs --weights'),
    (['--weights', '1,2'], 'must have 19 entries'),
    (['--weights', 'a,b'], 'must be numbers'),
    (['--query', '0'], 'not in the session: it asks questions 1..10'),
    (['--query', '99'], '--query 99 is not in the session'),
    (['--learned', '11'], '--learned 11 is not in the session'),
    (['--query', '12', '--iterations', '12', '--scenario', 'no-such-place'], 'unknown scenario'),
    (['--query', '1', '--iterations', '0'], '--iterations must be >= 1'),
])
def test_render_rejects_bad_input(tmp_path, capsys, argv, why):
    out = tmp_path / 'x.png'
    assert main(['render', '--out', str(out)] + argv) == EXIT_INPUT
    assert why in capsys.readouterr().err and not out.exists()


def test_render_to_a_missing_folder_is_one_line_exit_3(tmp_path):
    """The documented exit code and one line, no traceback, before any drawing."""
    missing = tmp_path / 'nonexistent' / 'x.png'
    proc = subprocess.run([sys.executable, '-m', 'pref_learning_ros', 'render', '--query', '3',
                           '--out', str(missing)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == EXIT_INPUT
    assert proc.stderr.startswith('pref-learning: error: cannot write ')
    assert 'does not exist' in proc.stderr and proc.stderr.count('\n') == 1, proc.stderr


def test_a_disk_error_while_writing_is_one_line_exit_3(tmp_path, capsys, monkeypatch):
    import pref_learning_ros.display.render_cli as render_cli

    def full(*args, **kwargs):
        raise OSError(28, 'No space left on device')
    monkeypatch.setattr(render_cli, 'render_learned', full)
    out = tmp_path / 'x.png'
    argv = ['render', '--weights', ','.join(['0.1'] * 18 + ['1']), '--out', str(out)]
    assert main(argv) == EXIT_INPUT
    err = capsys.readouterr().err
    assert err == f'pref-learning: error: cannot write {out}: No space left on device\n'


def test_render_needs_a_png_name(tmp_path, capsys):
    assert main(['render', '--query', '1', '--out', str(tmp_path / 'x.jpg')]) == EXIT_INPUT
    assert '.png' in capsys.readouterr().err


def test_an_unknown_environment_is_drawn_around_its_paths(tmp_path):
    from pref_learning_ros.core.model import Path, Sense, WeightSpace
    from pref_learning_ros.display.render import draw
    from pref_learning_ros.display.scene import scene_of
    from pref_learning_ros.environments.base import Scenario

    class Corridor(Scenario):
        ENVIRONMENT = 'corridor'
        name, sense, weight_space = 'corridor', Sense.COST, WeightSpace(2, 'sphere')
        start_goal_pairs = ('only',)

        @property
        def feature_names(self):
            return ('x', 'time')

        def planner(self, pair=0):
            raise NotImplementedError

    scene = scene_of(Corridor())
    assert (scene['environment'], scene['bounds'], scene['zones']) == ('corridor', None, [])
    a = Path(poses=[[0, 0, 0], [10, 0, 0]], features=[1, 2])
    b = Path(poses=[[0, 0, 0], [0, 10, 0]], features=[2, 1])
    out = draw(scene, {'A': a.poses, 'B': b.poses}, str(tmp_path / 'c.png'))
    assert _has_colour(out, COLOURS['A']) > 50 and _has_colour(out, COLOURS['B']) > 50


def test_a_scenario_with_a_cached_bank_says_so_and_shows_progress(capsys):
    """The first Driver render builds its bank for minutes: a line first, a progress bar."""
    from pref_learning_ros.display.render_cli import _prepare
    calls = []

    class Cached(type(load_scenario('mobile-s'))):
        def prepare(self, jobs=1, progress=False):
            calls.append(progress)

    scen = load_scenario('mobile-s')
    scen.__class__ = Cached
    _prepare(scen)
    assert calls == [True]
    assert 'loading the cached trajectory pool and bank' in capsys.readouterr().err
    _prepare(load_scenario('mobile-s'))                        # nothing cached: nothing said
    assert capsys.readouterr().err == ''
