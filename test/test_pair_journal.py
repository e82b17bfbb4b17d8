"""Robot-given pairs in the journal: the lines a live pair writes replay to the same contexts."""

from journal_helpers import resign
import numpy as np
from pref_learning_ros.core.journal import Journal, journal_path, JournalError
from pref_learning_ros.core.lookahead import LookaheadLearner, VARIANTS
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.environments.map.contexts import PairContexts
from pref_learning_ros.environments.map.pair_journal import (answered, map_key, opened,
                                                             plan_bank, restore, undone)
import pytest

ID = {'scenario': 'facility', 'seed': 3, 'run': 0}
START, GOALS = (1.5, 8.5, 0.0), [(16.0, 1.0), (9.0, 1.5)]


@pytest.fixture(scope='module')
def plain():
    """Return the facility, Ω of 40 weights, the file pair's bank and a learner with 2 answers."""
    scen = load_scenario('facility')
    w = scen.weight_space.sample(np.random.default_rng(3), 40)
    sg = scen.start_goal_pairs[0]
    bank = plan_bank(scen, w, sg.start, sg.goal)
    learner = LookaheadLearner(bank, VARIANTS['lookahead'])
    for choice in (0, 1):
        learner.answer(learner.select().id, choice)
    return scen, w, bank, learner


def _seeded(plain):
    scen, w, bank, learner = plain
    c = PairContexts(w, learner=learner)
    c.seed(bank, learner.history, learner.iteration + 1)
    return c


def _live(plain, j, commands):
    """Open the goals and answer on them as NavOutputs does, journaling every line first."""
    scen, w = plain[:2]
    c = _seeded(plain)
    for goal, cmds in zip(GOALS, commands):
        bank = plan_bank(scen, w, START, goal)
        j.append(opened(c.active + 1, START, goal, bank, scen, 1.0, 'goal pose'))
        c.open_context(bank)
        for cmd in cmds:
            if cmd == 'undo':
                j.append(undone(c, None, 2.0, 'test'))
                c.undo()
            else:
                j.append(answered(c, c.current.id, cmd, 2.0, 'test'))
                c.submit(c.current.id, cmd)
    return c


def _state(c):
    return (c.active, c.current, [(a.context, a.query_id, a.choice, a.row.a.tolist(),
                                   a.row.b.tolist()) for a in c.answers])


def test_a_journaled_session_of_two_pairs_restores_exactly(plain, tmp_path):
    path = journal_path(tmp_path, 'pairs')
    before = _live(plain, Journal.open(path, ID), [[0, 2, 'undo', 1], [1, 'undo']])
    back = Journal.open(path, ID)
    assert [len(p.steps) for p in back.pairs] == [4, 2]
    again = _seeded(plain)
    assert restore(again, plain[0], back.pairs) == 6
    assert _state(again) == _state(before) and again._next_id == before._next_id
    np.testing.assert_array_equal(again.estimate(), before.estimate())
    np.testing.assert_array_equal(again.log_posterior(), before.log_posterior())


def _tamper(path, line, **change):
    resign(path, line, **change)      # re-signed: a misfit to replay, not damage to detect


@pytest.fixture
def journaled(plain, tmp_path):
    path = journal_path(tmp_path, 'p')
    _live(plain, Journal.open(path, ID), [[0, 1]])
    return path


def test_a_pair_planned_elsewhere_is_refused_naming_it(plain, journaled):
    _tamper(journaled, 2, goal=[9.0, 1.5])                    # another goal: other paths
    with pytest.raises(JournalError, match=r'line 2: journaled pair 1 \(goal \(9.00, 1.50\)\) '
                                           r'does not fit.*same map: the planner'):
        restore(_seeded(plain), plain[0], Journal.open(journaled, ID).pairs)


def test_a_pair_on_another_map_is_refused_naming_both_maps(plain, journaled):
    scen, w = plain[:2]
    grid = scen.grid
    poses = np.asarray(plan_bank(scen, w, START, GOALS[0]).paths[0].poses)
    mx, my = (int(v[0]) for v in grid.world_to_cell(*poses[len(poses) // 2, :2, None]))
    values = grid.values.copy()
    values[my - 4:my + 5, mx - 4:mx + 5] = 100                # a block on one of its paths
    other = scen.with_grid(type(grid)(values, grid.resolution, grid.origin))
    with pytest.raises(JournalError, match=f'line 2: journaled pair 1 .*does not fit: its paths '
                                           f'are not the paths planned now .*planned on map '
                                           f'{map_key(scen)}, the map is now {map_key(other)}'):
        restore(_seeded(plain), other, Journal.open(journaled, ID).pairs)


@pytest.mark.parametrize('line, change, msg', [
    (3, {'query_id': 7}, r'line 3: answer to query 7 on journaled pair 1 \(goal \(16.00, '
                         r'1.00\), opened on line 2\) does not replay: the learner now asks'),
    (4, {'key_b': 'x'}, r'line 4: answer to query 4 on journaled pair 1 .*: its paths are not '
                        'the paths of this pair'),
])
def test_an_answer_that_does_not_replay_is_refused_naming_its_line(plain, journaled, line,
                                                                   change, msg):
    _tamper(journaled, line, **change)
    with pytest.raises(JournalError, match=msg):
        restore(_seeded(plain), plain[0], Journal.open(journaled, ID).pairs)


def test_an_undo_that_does_not_replay_is_refused(plain, tmp_path):
    path = journal_path(tmp_path, 'u')
    _live(plain, Journal.open(path, ID), [[0, 1, 'undo']])      # undoes query 4
    _tamper(path, 5, query_id=3)
    with pytest.raises(JournalError, match=r'line 5: undo of query 3 on journaled pair 1 .* '
                                           'does not replay: undo names query 3, the last '
                                           'answered is 4'):
        restore(_seeded(plain), plain[0], Journal.open(path, ID).pairs)
