"""Whole learning sessions over ROS 2 in one process: planner + learner + user proxy."""

import io
import os

import msg_adapters as ma
from nav_msgs.msg import Path as PathMsg
import numpy as np
from pref_learning_ros.core.metrics import path_error, weight_error
from pref_learning_ros.core.model import utility
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import (build_bank, make_learner, run_once,
                                                      run_streams, SimulationConfig,
                                                      true_weights)
from pref_learning_ros.nodes.common import LATCHED
from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from pref_learning_ros.nodes.user_proxy_node import UserProxyNode
from probe import Probe, query_status as status
import pytest
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray, String
import yaml

SCEN = load_scenario('mobile-s')
NAMES = SCEN.feature_names
TOPICS = {'query/answer': String, 'query/status': String, 'query/summary': String,
          'query/features': Float64MultiArray, 'query/path_a': PathMsg,
          'query/path_b': PathMsg, 'weights': Float64MultiArray,
          'plan/features': Float64MultiArray, 'user_proxy/status': String,
          'planner/reply': Float64MultiArray}


def _p(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


def start(graph, seed=0, run=0, iterations=10, proxy=True, learner_kw=None, proxy_kw=None,
          planners=('planner',)):
    """Probe first (so it hears every answer), then planner(s), learner and proxy."""
    probe = graph.add(Probe, topics=TOPICS)
    for name in planners:
        graph.add(PlannerNode, parameter_overrides=_p(start_goal_pair=run % 3),
                  cli_args=['--ros-args', '-r', f'__node:={name}'])
    learner = graph.add(LearnerNode, parameter_overrides=_p(
        seed=seed, run=run, max_iterations=iterations, **(learner_kw or {})))
    user = None
    if proxy:
        user = graph.add(UserProxyNode, parameter_overrides=_p(seed=seed, run=run,
                                                               **(proxy_kw or {})))
    return probe, learner, user


def reference(seed, run, iterations=10):
    """Return the core run, the true weights and the optimum that path error uses."""
    # the simulated proxy derives each answer from (seed, run, query content): derived=True
    rec = run_once(SCEN, SimulationConfig(seed=seed, iterations=iterations), run, derived=True)
    pair = run % 3
    w_u = true_weights(SCEN, seed, run)
    bank = build_bank(SCEN, pair, SCEN.weight_space.sample(run_streams(seed, run).bank,
                                                           SCEN.bank_size))
    u_star = max(SCEN.planner(pair).optimal_path(w_u).utility(w_u, SCEN.sense),
                 float(utility(bank.features, w_u, SCEN.sense).max()))
    return rec, w_u, u_star


@pytest.mark.parametrize('seed', range(10))
def test_ros_session_reproduces_the_core_run(graph, seed):
    run = seed                                   # runs 0..9 cover all three start-goal pairs
    rec, w_u, u_star = reference(seed, run)
    probe, learner, _ = start(graph, seed, run)
    assert graph.spin_until(lambda: learner.session is not None and learner.session.done
                            and len(probe.got['weights']) == 10, timeout=30)
    answers = [m.data for m in probe.got['query/answer']]
    assert answers == [f'{k + 1}:{a}' for k, a in enumerate(rec['answers'])]
    hist = learner.session.learner.history
    assert [[a.i, a.j] for a in hist] == rec['queries']
    w_hats = [ma.msg_to_matrix(m, NAMES) for m in probe.got['weights']]
    assert [t for t, _, _ in w_hats] == [f'estimate {k}' for k in range(1, 11)]
    np.testing.assert_allclose([weight_error(w[0], w_u) for _, _, w in w_hats],
                               rec['weight_error'], rtol=1e-9, atol=1e-12)
    # the planner node's path for each estimate, asked by request id like the demo does
    pub = probe.publisher('planner/request', Float64MultiArray)
    for k, (_, _, w) in enumerate(w_hats, start=1):
        pub.publish(ma.encode_request(f'check.{k}', w, NAMES))
    assert graph.spin_until(lambda: len(probe.got['planner/reply']) >= 10 + len(
        learner.requests))
    replies = {r.request_id: r for r in (ma.decode_reply(m, NAMES)
                                         for m in probe.got['planner/reply'])}
    errors = [path_error(float(utility(replies[f'check.{k}'].paths[0].features, w_u,
                                       SCEN.sense)), u_star) for k in range(1, 11)]
    np.testing.assert_allclose(errors, rec['path_error'], rtol=1e-9, atol=1e-12)
    # plan (latched) ends on the optimal path of the last estimate
    assert graph.spin_until(lambda: probe.got['plan/features'] and ma.msg_to_matrix(
        probe.last('plan/features'), NAMES)[0] == 'plan estimate 10')
    np.testing.assert_array_equal(ma.msg_to_matrix(probe.last('plan/features'), NAMES)[2][0],
                                  replies['check.10'].paths[0].features)
    np.testing.assert_allclose(learner.session.open_regret, rec['open_regret'][-1])
    assert len(learner.latencies_ms) == 9
    assert graph.spin_until(lambda: status(probe).get('state') == 'done')


def test_late_subscriber_gets_the_current_query(graph):
    probe, learner, _ = start(graph, proxy=False)
    assert graph.spin_until(lambda: probe.got['query/summary'])
    late = graph.add(Probe, topics=TOPICS, name='late_viewer')
    assert graph.spin_until(lambda: all(late.got[t] for t in (
        'query/summary', 'query/path_a', 'query/path_b', 'query/features', 'query/status')))
    q = learner.session.current
    doc = ma.parse_summary(late.last('query/summary'))
    assert doc['query_id'] == q.id == 1 and doc['iteration'] == 0
    pa, pb = late.last('query/path_a'), late.last('query/path_b')
    assert pa.header.stamp == pb.header.stamp
    assert doc['stamp'] == pytest.approx(ma.stamp_to_sec(pa.header.stamp))
    bank = learner.bank
    ref_a = bank.paths[bank.path_of[q.i]]
    np.testing.assert_allclose(ma.msg_to_poses(pa)[0][:, :2], ref_a.poses[:, :2])
    tag, _, f = ma.msg_to_matrix(late.last('query/features'), NAMES)
    assert tag == 'query 1'
    np.testing.assert_array_equal(f[0], ref_a.features)
    assert doc['answer_with'] == ('ros2 topic pub --once /query/answer std_msgs/msg/String '
                                  '"{data: A}"')


BAD_ANSWERS = ['C', '', 'maybe', '1:C', 'AB', '99:A', '0:B']


@pytest.mark.parametrize('text', BAD_ANSWERS)
def test_bad_answers_are_rejected_and_change_nothing(graph, text, capfd):
    probe, learner, _ = start(graph, proxy=False)
    assert graph.spin_until(lambda: learner.session is not None)
    before = (learner.session.current, learner.session.learner.log_posterior)
    pub = probe.publisher('query/answer', String)
    assert graph.spin_until(lambda: pub.get_subscription_count() > 0)
    pub.publish(String(data=text))
    assert graph.spin_until(lambda: learner.rejected == 1)
    assert graph.spin_until(lambda: 'rejected' in status(probe).get('last', ''))
    st = status(probe)
    assert st['iteration'] == 0 and st['query_id'] == 1 and st['state'] == 'asking'
    assert '[WARN]' in capfd.readouterr().err             # and a logged warning
    assert learner.session.current == before[0]
    np.testing.assert_array_equal(learner.session.learner.log_posterior, before[1])
    assert probe.got['weights'] == []
    # the learner still takes a good answer afterwards
    pub.publish(String(data='1:A'))
    assert graph.spin_until(lambda: learner.session.iteration == 1)


def test_stale_and_duplicate_answers_are_rejected(graph):
    probe, learner, _ = start(graph, proxy=False)
    assert graph.spin_until(lambda: learner.session is not None)
    pub = probe.publisher('query/answer', String)
    assert graph.spin_until(lambda: pub.get_subscription_count() > 0)
    pub.publish(String(data=' 1 : b '))
    assert graph.spin_until(lambda: learner.session.iteration == 1)
    logp = learner.session.learner.log_posterior
    cases = [('1:A', 'already answered'), ('1 B', 'already answered'),
             ('3:A', 'not the current query')]
    for k, (text, why) in enumerate(cases, start=1):
        pub.publish(String(data=text))
        assert graph.spin_until(lambda: learner.rejected == k)
        assert graph.spin_until(lambda: why in status(probe).get('last', ''))
        assert learner.session.iteration == 1 and learner.session.current.id == 2
        np.testing.assert_array_equal(learner.session.learner.log_posterior, logp)
    assert len(probe.got['weights']) == 1


def test_answer_before_the_bank_exists_is_rejected(graph):
    probe = graph.add(Probe, topics=TOPICS)
    learner = graph.add(LearnerNode)               # no planner: Ω cannot be built
    pub = probe.publisher('query/answer', String)
    assert graph.spin_until(lambda: pub.get_subscription_count() > 0)
    pub.publish(String(data='A'))
    assert graph.spin_until(lambda: learner.rejected == 1)
    assert graph.spin_until(lambda: 'still being built' in status(probe).get('last', ''))
    assert status(probe)['state'] == 'building' and learner.session is None


def test_answers_after_the_budget_are_rejected(graph):
    probe, learner, _ = start(graph, iterations=2)
    assert graph.spin_until(lambda: learner.session is not None and learner.session.done)
    pub = probe.publisher('query/answer', String)
    pub.publish(String(data='A'))
    assert graph.spin_until(lambda: learner.rejected == 1)
    assert learner.session.iteration == 2
    assert graph.spin_until(lambda: 'no query is open' in status(probe).get('last', ''))
    assert status(probe)['state'] == 'done'
    done = yaml.safe_load(probe.last('query/summary').data)
    assert done['query_id'] is None and 'budget' in done['reason']


def test_malformed_planner_replies_are_rejected(graph):
    probe = graph.add(Probe, topics=TOPICS)
    learner = graph.add(LearnerNode, parameter_overrides=_p(request_block=200))
    pub = probe.publisher('planner/reply', Float64MultiArray)
    rid = next(iter(learner.requests))
    w = learner.weights[:3]
    paths = SCEN.planner(0).optimal_paths(w)
    bad = ma.encode_reply(rid, '/fake', NAMES, paths)
    bad.data[5] = float('inf')
    assert graph.spin_until(lambda: pub.get_subscription_count() > 0)
    for msg in (bad, ma.encode_reply(rid, '/fake', NAMES, paths),          # 3 paths, 200 asked
                ma.encode_error(rid, '/fake', 'no map'),
                Float64MultiArray(data=[1.0, 2.0])):
        pub.publish(msg)
    assert graph.spin_until(lambda: learner.rejected == 4)
    assert learner.replies == {} and learner.session is None
    # a real planner still completes Ω afterwards
    graph.add(PlannerNode)
    assert graph.spin_until(lambda: learner.session is not None, timeout=15)


def test_two_planners_serve_one_learner_first_reply_wins(graph):
    probe, learner, _ = start(graph, seed=3, run=3, planners=('planner', 'planner_2'))
    planners = [n for n in graph.nodes if isinstance(n, PlannerNode)]
    assert graph.spin_until(lambda: learner.session is not None and learner.session.done
                            and len(probe.got['weights']) == 10, timeout=30)
    assert all(p.served == len(learner.requests) for p in planners)   # both answered all
    assert len(learner.replies) == len(learner.requests)              # one kept per id
    rec, _, _ = reference(3, 3)
    assert [m.data for m in probe.got['query/answer']] == [
        f'{k + 1}:{a}' for k, a in enumerate(rec['answers'])]


def test_planner_name_selects_one_of_several_planners(graph):
    probe, learner, _ = start(graph, proxy=False, planners=('planner', 'planner_2'),
                              learner_kw={'planner_name': '/planner_2'})
    assert graph.spin_until(lambda: learner.session is not None, timeout=15)
    assert set(learner.reply_from.values()) == {'/planner_2'}


def test_history_parameter_rebuilds_the_same_state(graph):
    hist = ['1:B', '2:A', '3:B']
    probe, learner, _ = start(graph, proxy=False, learner_kw={'history': hist})
    assert graph.spin_until(lambda: learner.session is not None)
    assert learner.session.iteration == 3 and learner.session.current.id == 4
    core = make_learner(SCEN, SimulationConfig(method=learner.method), 0, learner.bank, SCEN.p,
                        run_streams(0, 0).selector_seed)      # the node's method (issue 12)
    for text in hist:
        qid, choice = ma.parse_answer(text)
        core.select()
        core.answer(qid, choice)
    np.testing.assert_allclose(learner.session.learner.estimate(), core.estimate())
    assert core.select() == learner.session.current
    assert graph.spin_until(lambda: probe.got['query/summary'] and ma.parse_summary(
        probe.last('query/summary'))['query_id'] == 4)


def test_a_history_that_parses_but_does_not_replay_starts_no_session(graph):
    # '1:A' twice: the second names a query that is no longer open; nothing is half-applied
    probe, learner, _ = start(graph, proxy=False, learner_kw={'history': ['1:A', '2:B', '2:A']})
    assert graph.spin_until(lambda: status(probe).get('state') == 'failed', timeout=15)
    doc = status(probe)
    assert "history entry 3 of 3 ('2:A') does not replay" in doc['reason']
    assert learner.session is None and doc.get('query_id') is None
    assert not probe.got['query/features']                    # no query was ever asked


def _bad_features():
    f = np.ones((2, len(NAMES)))
    nan = f.copy()
    nan[1, 4] = np.nan
    return {
        'NaN': ma.matrix_to_msg(nan, NAMES, 'query 1'),
        'inf': Float64MultiArray(data=[np.inf] * len(NAMES)),
        'wrong width': ma.matrix_to_msg(f[:, 1:], NAMES[1:], 'query 1'),
        'three rows': ma.matrix_to_msg(np.ones((3, len(NAMES))), NAMES, 'query 1'),
        'no id': ma.matrix_to_msg(f, NAMES, 'query'),
    }


@pytest.mark.parametrize('case', list(_bad_features()))
def test_proxy_rejects_bad_query_features(graph, case, capfd):
    probe = graph.add(Probe, topics=TOPICS)
    user = graph.add(UserProxyNode)
    pub = probe.publisher('query/features', Float64MultiArray, LATCHED)
    pub.publish(_bad_features()[case])
    assert graph.spin_until(lambda: user.rejected == 1)
    assert graph.spin_until(lambda: probe.got['user_proxy/status'] and yaml.safe_load(
        probe.last('user_proxy/status').data).get('event') == 'rejected')
    graph.spin_for(0.2)
    assert 'rejected query/features' in capfd.readouterr().err
    assert probe.got['query/answer'] == [] and user.answered == set()
    # the answers stream was not touched: the next good query gets the core's first answer
    rec, _, _ = reference(0, 0, iterations=1)
    f = np.ones((2, len(NAMES)))
    pub.publish(ma.matrix_to_msg(f, NAMES, 'query 5'))
    graph.spin_for(0.2)
    assert probe.got['query/answer'] == []      # only the query the summary names is answered
    probe.publisher('query/summary', String, LATCHED).publish(
        ma.query_summary(5, 0, 10, NAMES, f[0], f[1]))
    assert graph.spin_until(lambda: probe.got['query/answer'])
    assert probe.last('query/answer').data in ('5:A', '5:B')


def test_simulated_mode_never_reads_stdin(graph, monkeypatch):
    class Trap(io.TextIOBase):
        def read(self, *a):
            raise AssertionError('simulated mode read stdin')

        readline = read

        def __iter__(self):
            raise AssertionError('simulated mode read stdin')

    monkeypatch.setattr('sys.stdin', Trap())
    probe, learner, user = start(graph, iterations=3)
    assert graph.spin_until(lambda: learner.session is not None and learner.session.done)
    assert user._reader is None and len(user.answered) == 3


def test_operator_mode_shows_both_paths_and_takes_keyboard_answers(graph):
    r, w = os.pipe()
    keys = os.fdopen(r, 'r')
    typed = os.fdopen(w, 'w')
    screen = io.StringIO()
    probe, learner, user = start(graph, proxy=False)
    user = graph.add(UserProxyNode, input_stream=keys, output_stream=screen,
                     parameter_overrides=_p(mode='operator'))
    # The query is shown as soon as it is complete; it is drawn again on the grid once the
    # latched map arrives (on a loaded machine the map can come second).
    assert graph.spin_until(lambda: 'path A' in screen.getvalue())
    view = screen.getvalue()
    assert '=== query 1 ===' in view and 'path B' in view and 'Which path is better' in view
    assert 'answer_with:' in view and view.count('S ') >= 2 and '##' in view
    typed.write('nonsense\n2:A\nb\n')
    typed.flush()
    assert graph.spin_until(lambda: learner.session.iteration == 1
                            and probe.got['query/answer'])
    assert [m.data for m in probe.got['query/answer']] == ['1 B']
    assert "cannot read answer 'nonsense" in screen.getvalue()
    assert 'no open query 2' in screen.getvalue()
    assert graph.spin_until(lambda: '=== query 2 ===' in screen.getvalue())
    typed.close()
    user._reader.join(timeout=5)
    assert not user._reader.is_alive()
    keys.close()


def _bad_operator_inputs():
    from nav_msgs.msg import OccupancyGrid
    path = PathMsg()
    path.poses = [ma.path_to_msg(SCEN.planner(0).optimal_path(
        SCEN.weight_space.sample(np.random.default_rng(0), 1)[0])).poses[0]]
    path.poses[0].pose.position.y = float('inf')
    grid = ma.grid_to_msg(SCEN.lattice.occupied, 30.0)
    grid.data = grid.data[:-1]
    return {'query/summary': (String, String(data='{not: [yaml')),
            'query/path_a': (PathMsg, path), 'query/path_b': (PathMsg, path),
            'planner/map': (OccupancyGrid, grid)}


@pytest.mark.parametrize('topic', list(_bad_operator_inputs()))
def test_operator_proxy_rejects_bad_inputs(graph, topic):
    probe = graph.add(Probe, topics=TOPICS)
    screen = io.StringIO()
    r, w = os.pipe()
    keys = os.fdopen(r, 'r')
    user = graph.add(UserProxyNode, input_stream=keys, output_stream=screen,
                     parameter_overrides=_p(mode='operator'))
    mtype, msg = _bad_operator_inputs()[topic]
    probe.publisher(topic, mtype, LATCHED).publish(msg)
    assert graph.spin_until(lambda: user.rejected == 1)
    assert graph.spin_until(lambda: probe.got['user_proxy/status'] and yaml.safe_load(
        probe.last('user_proxy/status').data).get('input') == topic)
    assert user._paths == {'a': None, 'b': None} and user._summary is None
    assert user._grid is None and screen.getvalue() == ''
    os.close(w)
    user._reader.join(timeout=5)
    keys.close()


@pytest.mark.parametrize('node, params', [
    (LearnerNode, {'max_iterations': 0}),
    (LearnerNode, {'p': 1.5}),
    (LearnerNode, {'request_timeout': 0.0}),
    (UserProxyNode, {'temperature': -1.0}),
])
def test_out_of_range_parameters_fail_loudly(graph, node, params):
    with pytest.raises(InvalidParameterValueException):
        node(context=graph.context, parameter_overrides=_p(**params))


@pytest.mark.parametrize('node, params', [
    (LearnerNode, {'method': 'greedy'}),
    (UserProxyNode, {'mode': 'telepathic'}),
    (LearnerNode, {'p': 0.5}),
    (UserProxyNode, {'true_weights': [1.0, 2.0]}),
])
def test_invalid_parameter_values_fail_loudly(graph, node, params):
    with pytest.raises(ValueError):
        node(context=graph.context, parameter_overrides=_p(**params))


def test_true_weights_parameter_sets_the_hidden_user(graph):
    w_u = true_weights(SCEN, 7, 7)
    probe, learner, user = start(graph, proxy_kw={'true_weights': w_u.tolist()})
    np.testing.assert_array_equal(user.user.weights, w_u)


def test_parameters_are_fixed_at_start(graph):
    learner = graph.add(LearnerNode)
    res = learner.set_parameters([Parameter('max_iterations', value=20)])
    assert not res[0].successful and learner.max_iterations == 10
