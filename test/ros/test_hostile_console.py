"""The console node under hostile topics and start-up input: refused with a reason, never ended."""

import json

from msg_adapters import query_summary
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.nodes.common import EXIT_CODES, StartupError
from pref_learning_ros.nodes.console_node import ConsoleNode
import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import String
from test_node_faults import _node

NAMES = load_scenario('mobile-s').feature_names
HOSTILE_STATUS = ['{iteration: .inf}', '[' * 20000, '{' * 20000, '{iteration: 1e999}',
                  '{iteration: ' + '9' * 5000 + '}', '{state: asking, open_regret: .nan}',
                  'a: &a [x, x]\nb: [*a, *a, *a]', '{state: asking, reason: 2001-01-01}',
                  '{iteration: [1]}', '{iteration: -3}', '{1: 2}', 'x' * 300_000]
HOSTILE_SUMMARY = ['{query_id: null, state: done, iterations: .inf}',
                   '{query_id: null, state: done, iterations: 99999999999999999999999}',
                   '{query_id: 1, iteration: .inf, A: {}, B: {}}', '[' * 20000,
                   '{query_id: 1, A: [1, 2], B: {}}', '{query_id: 1, A: {time: .inf}, B: {}}']


def _p(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


def _callback(node, topic):
    return next(s.callback for s in node.subscriptions if s.topic_name == f'/{topic}')


def test_hostile_status_and_summary_are_refused_and_the_console_keeps_its_page(graph):
    console = graph.add(ConsoleNode, parameter_overrides=_p(port=0))
    status, summary = _callback(console, 'query/status'), _callback(console, 'query/summary')
    status(String(data='{state: asking, iteration: 2, open_regret: 0.5}'))
    before = console.state.snapshot()[1]
    for k, text in enumerate(HOSTILE_STATUS):
        status(String(data=text))                       # raised (exit 8) before
        assert console.rejected == k + 1, text
    for k, text in enumerate(HOSTILE_SUMMARY):
        summary(String(data=text))
        assert console.rejected == len(HOSTILE_STATUS) + k + 1, text
    after = console.state.snapshot()[1]
    assert after == before and after['regret'] == [[2, 0.5]]
    json.dumps(after, allow_nan=False)                  # the page can still read its state


def test_a_stream_of_hostile_status_does_not_end_the_console(graph):
    """The measured failure: ~2,200 fuzzed status messages ended the console (exit 8)."""
    console = graph.add(ConsoleNode, parameter_overrides=_p(port=0))
    status = _callback(console, 'query/status')
    for k in range(3000):
        status(String(data=HOSTILE_STATUS[k % len(HOSTILE_STATUS)]))
    assert console.rejected == 3000
    good = query_summary(1, 0, 10, NAMES, [1.0] * len(NAMES), [2.0] * len(NAMES))
    _callback(console, 'query/summary')(good)
    status(String(data='{state: asking, iteration: 0}'))
    assert console.rejected == 3000 and console.state.snapshot()[1]['status']['state'] == 'asking'


def test_the_console_refuses_unknown_parameters(graph):
    console = graph.add(ConsoleNode, parameter_overrides=_p(port=0, prot=8081))
    with pytest.raises(StartupError, match="unknown parameter 'prot' .did you mean 'port'") as e:
        console.check_parameters()
    assert e.value.kind == 'unknown_parameter'


@pytest.mark.parametrize('args, kind, words', [
    (['port:=0', 'start_goal_pair:=9'], 'parameter',
     'start_goal_pair 9 does not exist in mobile-s (it has 3: 0..2)'),
    (['port:=0', 'prot:=1'], 'unknown_parameter', "unknown parameter 'prot'"),
])
def test_console_start_up_errors_are_one_line_with_their_exit_code(args, kind, words):
    rc, errors = _node('console_node', *args)
    assert rc == EXIT_CODES[kind], errors
    assert len(errors) == 1 and errors[0].startswith('console_node: error: ')
    assert words in errors[0]
