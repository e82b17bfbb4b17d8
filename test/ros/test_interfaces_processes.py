"""The learner's services and action across processes: planner and learner as node processes."""

from conftest import DOMAIN_ID
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig
from pref_learning_ros.nodes.process_runner import node_env, NodeProcesses
import pytest

pytest.importorskip('pref_learning_interfaces')
from action_msgs.msg import GoalStatus  # noqa: E402, I100
from test_interfaces import Client, WORD  # noqa: E402

SCEN = load_scenario('mobile-s')


@pytest.fixture
def nodes():
    procs = NodeProcesses(node_env(DOMAIN_ID))
    yield procs
    procs.stop()


def test_session_over_services_and_action_across_processes(graph, nodes):
    seed, run, n = 2, 2, 6
    rec = run_once(SCEN, SimulationConfig(seed=seed, iterations=n), run, derived=True)
    nodes.start('planner_node', {'start_goal_pair': run % 3})
    nodes.start('learner_node', {'seed': seed, 'run': run, 'max_iterations': n})
    c = Client(graph)
    # the learner must also discover this process's reply readers before it answers: a reply
    # sent before that is lost (server_is_ready sees one direction only); the typed query
    # arriving here, then a moment, is that settle
    assert graph.spin_until(lambda: c.queries, 60), nodes.describe_exits()
    graph.spin_for(1.0)
    gh = c.send_goal(max_questions=0, stop_threshold=-1.0)
    assert gh.accepted, nodes.describe_exits()
    assert not c.send_goal().accepted                       # one goal at a time
    assert graph.spin_until(lambda: c.feedback and c.feedback[-1].has_query, 60)
    first = rec['answers'][0]
    other = 'B' if first == 'A' else 'A'
    assert c.say(1, WORD[other]).accepted                   # a wrong answer, then undone
    r = c.take_back(1)
    assert r.accepted and r.next_query_id == 1
    for k, a in enumerate(rec['answers']):
        r = c.say(k + 1, WORD[a])
        assert r.accepted, r.reason
    res = c.result(gh, 20)
    assert res.status == GoalStatus.STATUS_SUCCEEDED
    assert list(res.result.answers) == [f'{k + 1}:{a}' for k, a in enumerate(rec['answers'])]
    assert graph.spin_until(lambda: len(c.feedback) == n + 3)   # topics: no order with result
    fb = [f.iteration for f in c.feedback]
    assert fb == [0, 1, 0] + list(range(1, n + 1))          # one per answer and per undo
    assert c.status().state == 'done' and not nodes.any_exited()
