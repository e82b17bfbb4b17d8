"""The durable session, undo, acknowledgements and liveness over ROS 2 (in one process)."""

import msg_adapters as ma
import numpy as np
from pref_learning_ros.core.journal import journal_path
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig
from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from pref_learning_ros.nodes.user_proxy_node import UserProxyNode
from probe import Probe, query_status as status
import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray, String

SCEN = load_scenario('mobile-s')
TOPICS = {'query/answer': String, 'query/status': String, 'query/summary': String,
          'query/features': Float64MultiArray}
FAST = {'heartbeat_period': 0.1}


def _p(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


def learner(graph, **kw):
    return graph.add(LearnerNode, parameter_overrides=_p(**{**FAST, **kw}))


def derived_answers(seed, run, iterations=10):
    rec = run_once(SCEN, SimulationConfig(seed=seed, iterations=iterations), run, derived=True)
    return ''.join(rec['answers'])


def test_answers_are_journaled_acknowledged_undone_and_resumed(graph, tmp_path):
    probe = graph.add(Probe, topics=TOPICS)
    graph.add(PlannerNode)
    kw = {'session': 'op-1', 'journal_folder': str(tmp_path)}
    first = learner(graph, **kw)
    assert graph.spin_until(lambda: first.session is not None, timeout=15)
    pub = probe.publisher('query/answer', String)
    assert graph.spin_until(lambda: pub.get_subscription_count() > 0)
    for k, text in enumerate(['1:A', '2 B', '3:B', 'undo', '2 undo', '2:A', '3:A'], start=1):
        pub.publish(String(data=text))
        assert graph.spin_until(lambda: first.accepted == k)
        if text == '2 undo':
            assert graph.spin_until(lambda: status(probe).get('ack') == '2:undo')
            assert status(probe)['query_id'] == 2 and status(probe)['answers'] == 'A'
    assert graph.spin_until(lambda: status(probe).get('ack') == '3:A')
    st = status(probe)
    assert st['answers'] == 'AAA' and st['query_id'] == 4 and st['rejected'] == 0
    pub.publish(String(data='2 undo'))                    # not the last answer: refused
    assert graph.spin_until(lambda: first.rejected == 1)
    lines = journal_path(tmp_path, 'op-1').read_text().splitlines()
    assert len(lines) == 1 + 7                            # header + every accepted command
    want = (first.session.current, first.session.learner.log_posterior)
    graph.remove(first)                                  # the learner goes away ...
    again = learner(graph, **kw)                          # ... and comes back
    assert graph.spin_until(lambda: again.session is not None, timeout=15)
    assert again.session.current == want[0] and again.session.iteration == 3
    np.testing.assert_array_equal(again.session.learner.log_posterior, want[1])
    assert graph.spin_until(lambda: 'resumed session' in status(probe).get('last', ''))
    assert '3 journaled answers replayed, 0 lost' in status(probe)['last']


def test_a_journal_of_another_set_up_refuses_to_start(graph, tmp_path):
    probe = graph.add(Probe, topics=TOPICS)
    graph.add(PlannerNode)
    first = learner(graph, session='s', journal_folder=str(tmp_path))
    assert graph.spin_until(lambda: first.session is not None, timeout=15)
    graph.remove(first)
    with pytest.raises(ValueError, match='another session set-up'):
        learner(graph, session='s', journal_folder=str(tmp_path), seed=3)
    with pytest.raises(ValueError, match='session name'):
        learner(graph, session='../etc', journal_folder=str(tmp_path))
    assert probe is not None


def test_no_planner_says_waiting_and_the_build_resumes_when_one_returns(graph):
    probe = graph.add(Probe, topics=TOPICS)
    node = learner(graph, planner_timeout=0.5, request_block=1, seed=2, run=2)
    assert graph.spin_until(lambda: status(probe).get('state') == 'waiting', timeout=3)
    assert status(probe)['reason'] == 'no planner'
    planner = graph.add(PlannerNode, parameter_overrides=_p(start_goal_pair=2))
    assert graph.spin_until(lambda: len(node.replies) >= 5, timeout=10)
    graph.remove(planner)                                # killed in the middle of the build
    assert graph.spin_until(lambda: status(probe).get('state') == 'waiting', timeout=3)
    assert status(probe)['reason'] == 'no planner'
    kept = len(node.replies)
    assert node.session is None and kept < len(node.requests)
    graph.spin_for(0.3)
    assert len(node.replies) == kept and status(probe)['state'] == 'waiting'
    back = graph.add(PlannerNode, parameter_overrides=_p(start_goal_pair=2))
    assert graph.spin_until(lambda: node.session is not None, timeout=30)
    assert back.served <= len(node.requests) - kept + 8  # resumed: at most the window again
    assert graph.spin_until(lambda: status(probe).get('state') == 'asking')


def test_no_answer_says_waiting_and_the_session_completes_when_the_proxy_returns(graph):
    probe = graph.add(Probe, topics=TOPICS)
    graph.add(PlannerNode, parameter_overrides=_p(start_goal_pair=1))
    node = learner(graph, answer_timeout=0.8, seed=1, run=1)
    user = graph.add(UserProxyNode, parameter_overrides=_p(seed=1, run=1, answer_delay=0.1))
    assert graph.spin_until(lambda: node.session is not None and node.session.iteration >= 3,
                            timeout=20)
    graph.remove(user)                                   # the proxy is lost mid-session
    assert graph.spin_until(lambda: status(probe).get('state') == 'waiting', timeout=3)
    st = status(probe)
    assert st['reason'] == 'no answer for 0.8 s' and st['query_age_s'] >= 0.8
    beats = st['heartbeat']
    assert graph.spin_until(lambda: status(probe)['heartbeat'] > beats + 2)
    assert status(probe)['state'] == 'waiting'
    graph.add(UserProxyNode, parameter_overrides=_p(seed=1, run=1))
    assert graph.spin_until(lambda: status(probe).get('state') == 'done', timeout=30)
    assert status(probe)['answers'] == derived_answers(1, 1)


def test_a_restarted_proxy_answers_the_open_query_again(graph):
    probe = graph.add(Probe, topics=TOPICS)
    graph.add(PlannerNode)
    node = learner(graph, max_iterations=10)
    user = graph.add(UserProxyNode, parameter_overrides=_p(answer_delay=0.3))
    assert graph.spin_until(lambda: node.session is not None and node.session.iteration >= 2,
                            timeout=20)
    graph.remove(user)                                   # gone with an answer pending
    graph.spin_for(0.5)
    graph.add(UserProxyNode)
    assert graph.spin_until(lambda: status(probe).get('state') == 'done', timeout=30)
    assert status(probe)['answers'] == derived_answers(0, 0)


def test_paced_requests_at_request_block_one_are_never_dropped_or_resent(graph):
    """200 one-weight requests: each is sent once and served once (no queue overflow)."""
    probe = graph.add(Probe, topics=TOPICS)
    planner = graph.add(PlannerNode)
    node = learner(graph, request_block=1)
    assert graph.spin_until(lambda: node.session is not None, timeout=30)
    assert planner.served == len(node.requests) == 200 and planner.rejected == 0
    assert graph.spin_until(lambda: probe.got['query/summary'])
    assert ma.parse_summary(probe.last('query/summary'))['query_id'] == 1


def test_a_valid_answer_survives_a_burst_of_junk_and_each_rejection_is_counted(graph):
    """F7: a valid answer, then 50 junk answers at once from another node (queue was 10)."""
    probe = graph.add(Probe, topics=TOPICS)
    graph.add(PlannerNode)
    node = learner(graph)
    assert graph.spin_until(lambda: node.session is not None, timeout=15)
    pub = probe.publisher('query/answer', String)
    assert graph.spin_until(lambda: pub.get_subscription_count() > 0)
    for k in range(6):
        pub.publish(String(data=f'{k + 1}:B'))
        for n in range(50):
            pub.publish(String(data=f'junk {n}'))
    assert graph.spin_until(lambda: node.rejected == 300 and node.session.iteration == 6,
                            timeout=20)
    assert graph.spin_until(lambda: status(probe).get('rejected') == 300)
    st = status(probe)
    assert st['answers'] == 'BBBBBB' and st['ack'] == '6:B' and st['dropped'] == 0


def test_a_journal_replayed_against_other_paths_fails_and_takes_no_answers(graph, tmp_path):
    probe = graph.add(Probe, topics=TOPICS)
    kw = {'session': 'map', 'journal_folder': str(tmp_path)}
    planner = graph.add(PlannerNode)                      # start-goal pair 0
    first = learner(graph, **kw)
    assert graph.spin_until(lambda: first.session is not None, timeout=15)
    pub = probe.publisher('query/answer', String)
    assert graph.spin_until(lambda: pub.get_subscription_count() > 0)
    pub.publish(String(data='1:A'))
    assert graph.spin_until(lambda: first.accepted == 1)
    graph.remove(first)
    graph.remove(planner)
    graph.add(PlannerNode, parameter_overrides=_p(start_goal_pair=1))   # other paths
    again = learner(graph, **kw)
    assert graph.spin_until(lambda: status(probe).get('state') == 'failed', timeout=15)
    assert 'not the paths of this' in status(probe)['reason'] and again.session is None
    pub.publish(String(data='A'))
    assert graph.spin_until(lambda: again.rejected == 1)
    assert len(journal_path(tmp_path, 'map').read_text().splitlines()) == 2
