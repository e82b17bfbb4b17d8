"""A learner restarted on a map resumes its robot-given start-goal pairs from the journal."""

import json

from geometry_msgs.msg import PoseStamped
from journal_helpers import resign
import msg_adapters.nav as nav
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
from pref_learning_ros.core.journal import journal_path
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.nodes.common import LATCHED
from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from probe import Probe, query_status as status
import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import String
from test_map_nodes import _pose, scenario_file

GOAL = (1.6, 0.8)


def serve_map(graph, scen, name='map_server'):
    """Serve the live map (one more obstacle than the file's) and the zone mask, latched."""
    served = graph.add(Probe, topics={}, name=name)
    live = scen.grid.values.copy()
    live[30, 5:12] = 100
    served.publisher('map', OccupancyGrid, LATCHED).publish(
        nav.gridmap_to_msg(live, scen.grid, 'map'))
    zones = np.where(scen.zone_of == 0, 10, np.where(scen.zone_of == 1, 20, 0))
    served.publisher('zone_mask', OccupancyGrid, LATCHED).publish(
        nav.gridmap_to_msg(zones, scen.grid, 'map'))
    return served


class Map:
    """A map_server, a planner and a journaled learner on the tiny map; restart helpers."""

    def __init__(self, graph, tmp_path):
        self.graph, path = graph, scenario_file(tmp_path)
        self.scen = load_scenario(path)
        self.server = serve_map(graph, self.scen)
        self.params = [Parameter('scenario', value=str(path)),
                       Parameter('max_iterations', value=6), Parameter('session', value='m'),
                       Parameter('journal_folder', value=str(tmp_path / 'state'))]
        graph.add(PlannerNode, parameter_overrides=self.params[:1])
        self.probe = graph.add(Probe, topics={'query/status': String, 'query/path_a': PathMsg})
        self.user = graph.add(Probe, topics={}, name='user')
        self.learner = self.start()
        assert graph.spin_until(lambda: self.learner.nav.map_input.live, timeout=20)

    def start(self):
        node = self.graph.add(LearnerNode, parameter_overrides=self.params)
        assert self.graph.spin_until(lambda: node.session is not None or node.failed, timeout=30)
        return node

    def restart(self):
        self.graph.remove(self.learner)
        self.learner = self.start()
        return self.learner

    def send(self, topic, msg, until):
        pub = self.user.publisher(topic, type(msg))
        assert self.graph.spin_until(lambda: pub.get_subscription_count() > 0)
        pub.publish(msg)
        assert self.graph.spin_until(lambda: until in status(self.probe).get('last', ''),
                                     timeout=20), status(self.probe)


def snapshot(node):
    """Return the robot-given pairs' state: everything a restart must give back."""
    c = node.nav.contexts
    rows = [(a.context, a.query_id, a.choice, a.row.a.tolist(), a.row.b.tolist())
            for a in c.answers]
    return ((c.active, c.current, c._next_id, rows, node.nav.start, node.nav.goal),
            c.estimate(), c.log_posterior())


def _pair_session(m):
    """Answer the file pair once, open a goal, answer 2 queries on it and undo the second."""
    m.send('query/answer', String(data='1:A'), 'accepted 1:A')
    m.send('goal_pose', _pose(PoseStamped, *GOAL), 'new start-goal pair 1')
    q = m.learner.nav.contexts.current.id
    m.send('query/answer', String(data=f'{q}:B'), f'accepted {q}:B on pair 1')
    m.send('query/answer', String(data='same'), f'accepted {q + 1}:= on pair 1')
    m.send('query/answer', String(data='undo'), f'undid the answer to query {q + 1} on pair 1')
    st = status(m.probe)                      # pair commands are acknowledged like the others
    assert st['ack'] == f'{q + 1}:undo' and st['accepted'] == 4


def test_a_restarted_learner_resumes_its_robot_given_pair(graph, tmp_path):
    m = Map(graph, tmp_path)
    _pair_session(m)
    want, est, logp = snapshot(m.learner)
    assert want[0] == 1 and [r[2] for r in want[3]] == [0, 1] and want[1].id == want[2] == 3
    lines = journal_path(tmp_path / 'state', 'm').read_text().splitlines()
    kinds = [json.loads(t)['kind'] for t in lines[1:]]
    assert kinds == ['answer', 'pair', 'pair_answer', 'pair_answer', 'pair_undo']
    assert json.loads(lines[0])['version'] == 3
    again = m.restart()
    assert graph.spin_until(lambda: again.nav.contexts is not None and
                            '1 robot-given pair(s) restored' in status(m.probe).get('last', ''),
                            timeout=20), status(m.probe)
    got, got_est, got_logp = snapshot(again)
    assert got == want and again.session.iteration == 1
    np.testing.assert_array_equal(got_est, est)
    np.testing.assert_array_equal(got_logp, logp)
    st = status(m.probe)
    assert (st['state'], st['pair'], st['pair_query_id'], st['pair_answers']) == \
        ('asking', 1, 3, 'AB')
    assert '3 answers and undos replayed' in st['last'] and 'asking on pair 1' in st['last']

    def shows_the_pair_query():
        end = m.probe.last('query/path_a').poses[-1].pose.position
        return np.hypot(end.x - GOAL[0], end.y - GOAL[1]) < 0.1
    assert graph.spin_until(shows_the_pair_query)
    m.send('query/answer', String(data='3:A'), 'accepted 3:A on pair 1')   # and it goes on
    assert len(journal_path(tmp_path / 'state', 'm').read_text().splitlines()) == 7


def test_a_pair_command_the_journal_cannot_take_is_refused_and_changes_nothing(graph, tmp_path,
                                                                               monkeypatch):
    m = Map(graph, tmp_path)
    _pair_session(m)
    want = snapshot(m.learner)[0]

    def disk_full(entry):
        raise OSError(28, 'No space left on device')
    monkeypatch.setattr(m.learner.journal, 'append', disk_full)
    for text, reason in (('3:A', 'answer not taken'), ('undo', 'undo not done')):
        m.send('query/answer', String(data=text), reason)
        assert 'the journal cannot be written' in status(m.probe)['last']
        assert snapshot(m.learner)[0] == want
    m.send('goal_pose', _pose(PoseStamped, 0.3, 2.3), 'the pair is not opened')
    assert snapshot(m.learner)[0] == want


def test_pairs_planned_on_the_live_map_wait_for_it_then_restore(graph, tmp_path):
    m = Map(graph, tmp_path)
    _pair_session(m)
    want, est, _ = snapshot(m.learner)
    graph.remove(m.server)                         # the map_server is gone: no live map
    again = m.restart()
    assert graph.spin_until(lambda: status(m.probe).get('state') == 'waiting')
    assert 'waiting for it on /map' in status(m.probe)['reason']
    assert again.nav.contexts is None and not again.nav.map_input.live
    m.send('query/answer', String(data='A'), 'rejected answer')
    assert again.session.iteration == 1                 # the plain session took nothing
    serve_map(graph, m.scen, 'map_server_2')
    assert graph.spin_until(lambda: again.nav.contexts is not None, timeout=20)
    assert snapshot(again)[0] == want
    np.testing.assert_array_equal(snapshot(again)[1], est)
    assert graph.spin_until(lambda: status(m.probe).get('state') == 'asking')


@pytest.mark.parametrize('line, change, reason', [
    (3, {'goal': [0.3, 2.3]}, 'line 3: journaled pair 1 (goal (0.30, 2.30)) does not fit'),
    (5, {'query_id': 9}, 'line 5: answer to query 9 on journaled pair 1'),
])
def test_a_journaled_pair_that_no_longer_fits_is_refused(graph, tmp_path, line, change,
                                                         reason):
    m = Map(graph, tmp_path)
    _pair_session(m)
    path = journal_path(tmp_path / 'state', 'm')
    graph.remove(m.learner)             # stopped, then edited and signed again: a misfit to
    resign(path, line, **change)        # replay, not damage to detect
    before = path.read_bytes()
    again = m.learner = m.start()
    assert graph.spin_until(lambda: status(m.probe).get('state') == 'failed', timeout=20)
    st = status(m.probe)
    assert reason in st['reason'] and str(path) in st['reason'], st
    assert again.session is None and again.nav.contexts is None
    m.send('query/answer', String(data='A'), 'rejected answer')
    m.send('goal_pose', _pose(PoseStamped, *GOAL), 'rejected goal pose')
    assert path.read_bytes() == before                   # nothing journaled on top of it
