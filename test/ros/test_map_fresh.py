"""One session on a robot-given pair: every output describes the current state (issue 20 §3)."""

from geometry_msgs.msg import PoseStamped
from msg_adapters import msg_to_matrix, msg_to_poses
import msg_adapters.nav as nav
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.environments.map.mask import preference_mask
from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from probe import Probe
import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray, String
from test_map_nodes import _pose, _status, scenario_file
from visualization_msgs.msg import MarkerArray
import yaml

GOAL = (1.6, 0.8)
TOPICS = {'query/status': String, 'query/summary': String, 'weights': Float64MultiArray,
          'plan': PathMsg, 'preferred_plan': PathMsg, 'preference_mask': OccupancyGrid,
          'markers': MarkerArray, 'query/path_a': PathMsg, 'planner/map': OccupancyGrid}


@pytest.fixture
def pair(graph, tmp_path):
    path = scenario_file(tmp_path)
    params = [Parameter('scenario', value=str(path))]
    graph.add(PlannerNode, parameter_overrides=params)
    learner = graph.add(LearnerNode, parameter_overrides=params + [
        Parameter('max_iterations', value=4)])
    probe = graph.add(Probe, topics=TOPICS)
    assert graph.spin_until(lambda: _status(probe, 'query/status').get('state') == 'asking',
                            timeout=30)
    goal = probe.publisher('goal_pose', PoseStamped)
    assert graph.spin_until(lambda: goal.get_subscription_count() > 0)
    goal.publish(_pose(PoseStamped, *GOAL))
    assert graph.spin_until(lambda: 'new start-goal pair 1' in
                            _status(probe, 'query/status').get('last', ''), timeout=20)
    answer = probe.publisher('query/answer', String)
    assert graph.spin_until(lambda: answer.get_subscription_count() > 0)
    return graph, load_scenario(path), learner, probe, answer


def fresh(graph, scen, learner, probe) -> None:
    """Wait until every output shows the contexts' current state, and check each one."""
    c = learner.nav.contexts
    est, n, q = c.estimate(), len(c.answers), c.current
    want_plan = learner.nav.planner().optimal_path(est).poses
    mask, _ = preference_mask(scen.map_lattice, est, scen.mask_costs)

    def last(topic):
        return probe.last(topic)

    def status_ok():
        st = _status(probe, 'query/status')
        return (st.get('iteration') == n and st.get('query_id') == (q.id if q else None)
                and st.get('pair') == c.active)

    def weights_ok():
        m = last('weights')
        return m is not None and msg_to_matrix(m, scen.feature_names)[0].startswith(
            f'estimate {n} pair {c.active} ')

    def plan_ok(topic):
        m = last(topic)
        return m is not None and len(m.poses) == len(want_plan) and np.allclose(
            msg_to_poses(m)[0], want_plan, atol=1e-9)

    def mask_ok():
        m = last('preference_mask')
        return m is not None and np.array_equal(nav.occupancy_to_gridmap(m).values, mask)

    def markers_ok():                              # query A's line ends where path A ends
        m = last('markers')
        if m is None or q is None:
            return m is not None
        b = c.bank
        end = b.paths[b.path_of[q.i]].poses[-1]
        line = [k for k in m.markers if k.ns == 'query' and k.id == 0]
        return bool(line) and np.hypot(line[0].points[-1].x - end[0],
                                       line[0].points[-1].y - end[1]) < 1e-6

    assert graph.spin_until(lambda: status_ok() and weights_ok() and plan_ok('plan') and
                            plan_ok('preferred_plan') and mask_ok() and markers_ok(),
                            timeout=20), (status_ok(), weights_ok(), plan_ok('plan'),
                                          plan_ok('preferred_plan'), mask_ok(), markers_ok())
    st = _status(probe, 'query/status')
    assert st['answers'] == st['pair_answers'] == ''.join('AB='[a.choice] for a in c.answers)
    assert st['open_regret'] == pytest.approx(c.open_regret, rel=1e-4, abs=1e-9)
    _, _, w = msg_to_matrix(last('weights'), scen.feature_names)
    assert np.allclose(w[0], est)
    if q is not None:                              # the query shown is the open one
        summary = yaml.safe_load(last('query/summary').data)
        assert summary['query_id'] == q.id and summary['iteration'] == n
        a = learner.nav.contexts.bank
        want_a = a.paths[a.path_of[q.i]].poses
        assert np.allclose(msg_to_poses(last('query/path_a'))[0], want_a)


def test_every_output_follows_answers_and_undos_on_a_robot_pair(pair):
    graph, scen, learner, probe, answer = pair
    assert graph.spin_until(lambda: probe.got['planner/map'])      # the map, drawable
    drawn = nav.occupancy_to_gridmap(probe.last('planner/map'))
    assert drawn.values.shape == scen.grid.values.shape            # small maps: as they are
    assert np.array_equal(drawn.values == 100, scen.grid.values != 0)
    fresh(graph, scen, learner, probe)
    for text in ('A', 'B', 'undo', 'same'):
        q = learner.nav.contexts.current.id
        last = learner.nav.contexts.answers[-1].query_id if text == 'undo' else q
        answer.publish(String(data=f'{last} {text}'))
        letter = {'A': 'A', 'B': 'B', 'same': '=', 'undo': 'undo'}[text]
        ack = f'{last}:{letter}'
        assert graph.spin_until(lambda: _status(probe, 'query/status').get('ack') == ack,
                                timeout=20), _status(probe, 'query/status').get('last')
        fresh(graph, scen, learner, probe)
        st = _status(probe, 'query/status')
        assert st['answer_to_query_ms'] > 0


def test_max_iterations_counts_the_session_on_every_pair(pair):
    graph, scen, learner, probe, answer = pair
    for k in range(4):                                     # max_iterations 4: the session's
        q = learner.nav.contexts.current.id
        answer.publish(String(data=f'{q} {"AB"[k % 2]}'))
        assert graph.spin_until(lambda: len(learner.nav.contexts.answers) == k + 1)
    assert graph.spin_until(lambda: _status(probe, 'query/status').get('state') == 'done')
    st = _status(probe, 'query/status')
    assert st['iteration'] == 4 and 'iteration budget of 4 reached' in st['reason']
    assert st['query_id'] is None
    assert graph.spin_until(lambda: yaml.safe_load(probe.last('query/summary').data)
                            .get('state') == 'done')
    done = yaml.safe_load(probe.last('query/summary').data)
    assert done['query_id'] is None and 'iteration budget of 4' in done['reason']
    assert graph.spin_until(lambda: len(probe.last('query/path_a').poses) == 0)
    fresh(graph, scen, learner, probe)
    rejected = st['rejected']
    answer.publish(String(data='A'))                        # nothing is open: refused
    assert graph.spin_until(lambda: _status(probe, 'query/status')['rejected'] > rejected)
    assert 'iteration budget of 4' in _status(probe, 'query/status')['last']
    assert len(learner.nav.contexts.answers) == 4
