"""Nodes under faults: guarded callbacks, clear start-up, trust lists, the proxy's one query."""

import io
import os
import subprocess
import sys

import msg_adapters as ma
import numpy as np
from pref_learning_ros.nodes import common
from pref_learning_ros.nodes.common import EXIT_CODES, private_discovery, StartupError
from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from pref_learning_ros.nodes.trust import GRACE_S
from pref_learning_ros.nodes.user_proxy_node import UserProxyNode
from probe import Probe, query_status as status
import pytest
import rclpy
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray, String
from test_session import NAMES, reference, start, TOPICS
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _p(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


def _node(module, *ros_args, params_file=None):
    """Start one node process that must fail at start-up; return (rc, stderr lines)."""
    cmd = [sys.executable, '-m', f'pref_learning_ros.nodes.{module}', '--ros-args']
    for a in ros_args:
        cmd += ['-p', a]
    if params_file:
        cmd += ['--params-file', params_file]
    env = dict(os.environ, PYTHONPATH=ROOT)
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120,
                         stdin=subprocess.DEVNULL)
    return out.returncode, [ln for ln in out.stderr.splitlines() if 'error' in ln]


@pytest.mark.parametrize('module, args, kind, words', [
    ('learner_node', ['p:=abc'], 'parameter', "'p'"),
    ('learner_node', ['bank_size:=1'], 'parameter', 'out of range'),
    ('learner_node', ['max_iteration:=3'], 'unknown_parameter', "did you mean 'max_iterations'"),
    ('learner_node', ['scenario:=nope'], 'scenario', "unknown scenario 'nope'"),
    ('learner_node', ["history:=['1:A', 'x']"], 'history', 'history entry 2 of 2'),
    ('planner_node', ['max_request_rows:=0'], 'parameter', 'max_request_rows'),
    ('user_proxy_node', ['mode:=robot'], 'parameter', 'one of simulated, operator'),
])
def test_startup_failures_are_one_line_with_a_distinct_exit_code(module, args, kind, words):
    rc, errors = _node(module, *args)
    assert rc == EXIT_CODES[kind]
    assert len(errors) == 1 and errors[0].startswith(f'{module}: error: ')
    assert words in errors[0]


def test_params_file_typos_are_named_with_the_closest_key(tmp_path):
    f = tmp_path / 'proxy.yaml'
    f.write_text('/**/user_proxy:\n  ros__parameters:\n    temprature: 2.0\n')
    rc, errors = _node('user_proxy_node', params_file=str(f))
    assert rc == EXIT_CODES['unknown_parameter']
    assert "unknown parameter 'temprature' (did you mean 'temperature'?)" in errors[0]


def test_discovery_defaults_and_warnings():
    env = {}
    notes = private_discovery(env, warn=lambda s: None)
    assert env == {'ROS_DOMAIN_ID': '42', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    assert 'unset' in notes[0]
    env = {'ROS_DOMAIN_ID': '0', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}
    notes = private_discovery(env, warn=lambda s: None)
    assert env['ROS_DOMAIN_ID'] == '0' and len(notes) == 2
    assert 'domain every ROS machine shares' in notes[0] and 'subnet' in notes[1]
    assert private_discovery({'ROS_DOMAIN_ID': '7', 'ROS_AUTOMATIC_DISCOVERY_RANGE':
                              'LOCALHOST'}, warn=lambda s: None) == []


@pytest.mark.parametrize('shut_down, code', [(True, 0), (False, EXIT_CODES['runtime'])])
def test_a_wait_set_error_after_sigint_is_a_clean_stop(monkeypatch, capsys, shut_down, code):
    """A shutdown by SIGINT between two waits (RCLError, not ExternalShutdown) exits 0."""
    ctx = rclpy.Context()
    ctx.init()
    node = rclpy.create_node('spin_race', context=ctx)

    def spin(n):
        if shut_down:
            ctx.shutdown()              # what rclpy's SIGINT handler does from its thread
        raise RuntimeError('failed to initialize wait set: the given context is not valid')
    monkeypatch.setattr(common.rclpy, 'spin', spin)
    try:
        assert common._spin(node, 'planner_node') == code
    finally:
        node.destroy_node()
        ctx.try_shutdown()
    err = capsys.readouterr().err
    assert ('planner_node: error: ' in err) == (not shut_down), err


def test_an_int_for_a_double_is_taken_and_every_parameter_has_a_value(graph):
    learner = graph.add(LearnerNode, parameter_overrides=_p(p=1, stop_threshold=0))
    assert learner.p == 1.0 and isinstance(learner.p, float)
    assert learner.get_parameter('stop_threshold').value == 0.0
    user = graph.add(UserProxyNode)
    for node in (learner, user):      # what `ros2 param dump` asks: every value, none unset
        names = node.list_parameters([], 0).names
        values = node.get_parameters(names)
        assert len(values) == len(names) >= 10
    assert learner.get_parameter('history').value == []
    assert user.get_parameter('true_weights').value == []


def test_unknown_parameters_are_refused_with_a_suggestion(graph):
    learner = graph.add(LearnerNode, parameter_overrides=_p(max_iteration=3))
    with pytest.raises(StartupError, match="did you mean 'max_iterations'") as info:
        learner.check_parameters()
    assert info.value.kind == 'unknown_parameter'


def test_lattice_planner_does_not_advertise_other_agent(graph):
    planner = graph.add(PlannerNode)
    topics = dict(planner.get_publisher_names_and_types_by_node('planner', '/'))
    assert '/plan' in topics and '/plan/other_agent' not in topics


def test_a_failing_callback_is_caught_counted_and_reported(graph, monkeypatch):
    probe = graph.add(Probe, topics=TOPICS)
    user = graph.add(UserProxyNode)

    def boom(msg):
        raise RuntimeError('kaboom')
    monkeypatch.setattr('pref_learning_ros.nodes.user_proxy_node.parse_summary', boom)
    assert user.on_summary(String(data='query_id: 1')) is None
    assert user.faults == 1 and user.rejected == 1
    assert graph.spin_until(lambda: probe.got['user_proxy/status'] and 'kaboom' in
                            probe.last('user_proxy/status').data)
    doc = yaml.safe_load(probe.last('user_proxy/status').data)
    assert doc['event'] == 'rejected' and 'internal error' in doc['reason']


def test_f4_features_for_future_ids_are_never_answered(graph):
    probe = graph.add(Probe, topics=TOPICS)
    user = graph.add(UserProxyNode)
    f = np.arange(2 * len(NAMES), dtype=float).reshape(2, len(NAMES))
    user.on_summary(ma.query_summary(1, 0, 10, NAMES, f[0], f[1]))
    for qid in (2, 3, 4, 5, 6):                    # forged "future" queries
        user.on_features(ma.matrix_to_msg(f[::-1], NAMES, f'query {qid}'))
    user.on_features(ma.matrix_to_msg(f[::-1], NAMES, 'query 1'))   # disagrees with summary
    graph.spin_for(0.2)
    assert probe.got['query/answer'] == [] and user.answered == set()
    user.on_features(ma.matrix_to_msg(f, NAMES, 'query 1'))
    assert graph.spin_until(lambda: probe.got['query/answer'])
    assert [m.data for m in probe.got['query/answer']] in (['1:A'], ['1:B'])
    assert len(user._features) <= 4


def test_f6_a_forged_null_summary_does_not_end_the_operator_session(graph):
    screen = io.StringIO()
    r, w = os.pipe()
    keys = os.fdopen(r, 'r')
    user = graph.add(UserProxyNode, input_stream=keys, output_stream=screen,
                     parameter_overrides=_p(mode='operator'))
    f = np.ones((2, len(NAMES)))
    user.on_summary(ma.query_summary(3, 2, 10, NAMES, f[0], f[1]))
    user.on_summary(String(data='{query_id: null}'))
    assert user._pending == 3 and user.rejected == 1
    assert 'session finished' not in screen.getvalue()
    user.on_summary(String(data='[' * 5000))
    user.on_summary(String(data='query_id: 3\nstamp: soon\n'))
    assert user._pending == 3 and user.rejected == 3
    os.close(w)
    user._reader.join(timeout=5)
    keys.close()


def test_done_clears_the_query_paths_and_invites_nothing(graph):
    probe, learner, _ = start(graph, iterations=2)
    assert graph.spin_until(lambda: learner.session is not None and learner.session.done)
    assert graph.spin_until(lambda: probe.got['query/path_a'] and
                            len(probe.last('query/path_a').poses) == 0 and
                            len(probe.last('query/path_b').poses) == 0)
    probe.publisher('query/answer', String).publish(String(data='A'))
    assert graph.spin_until(lambda: 'finished' in str(status(probe).get('last')))
    assert 'ros2 topic pub' not in status(probe)['last']


def test_a_stale_answer_hint_names_the_open_query(graph):
    probe, learner, _ = start(graph, proxy=False)
    assert graph.spin_until(lambda: learner.session is not None)
    probe.publisher('query/answer', String).publish(String(data='5:A'))
    assert graph.spin_until(lambda: 'rejected' in str(status(probe).get('last')))
    last = status(probe)['last']
    assert '"{data: 1 A}"' in last and '"{data: A}"' not in last


def test_f8_a_20000_row_request_is_refused_at_once(graph):
    probe = graph.add(Probe, topics={'planner/reply': Float64MultiArray})
    planner = graph.add(PlannerNode)
    w = np.tile(np.ones(len(NAMES)) / len(NAMES), (20_000, 1))
    probe.publisher('planner/request', Float64MultiArray).publish(
        ma.encode_request('big.1', w, NAMES))
    assert graph.spin_until(lambda: probe.got['planner/reply'], timeout=5)
    err = ma.decode_reply(probe.last('planner/reply'))
    assert err.request_id == 'big.1' and 'at most 1000' in err.error
    assert planner.served == 0 and planner.rejected == 1


def test_untrusted_answer_sources_are_refused_and_the_session_then_completes(graph):
    rec, _, _ = reference(0, 0)
    probe, learner, _ = start(graph, proxy=False, learner_kw={
        'trusted_answer_sources': ['/user_proxy']})
    mallory = graph.add(Probe, topics={}, name='mallory')
    assert graph.spin_until(lambda: learner.session is not None, timeout=30)
    pub = mallory.publisher('query/answer', String)
    assert graph.spin_until(lambda: learner.count_publishers('query/answer') >= 1)
    pub.publish(String(data='1:A'))
    assert graph.spin_until(lambda: 'untrusted publisher(s) /mallory' in str(
        status(probe).get('last')))
    assert learner.session.iteration == 0
    graph.nodes.remove(mallory)
    graph.executor.remove_node(mallory)
    mallory.destroy_node()
    graph.spin_for(GRACE_S + 0.5)
    graph.add(UserProxyNode, parameter_overrides=_p(seed=0, run=0))
    assert graph.spin_until(lambda: learner.session.done, timeout=30)
    assert ''.join('AB'[a.choice] for a in learner.session.learner.history) == \
        ''.join(rec['answers'])


def test_a_renamed_planner_keeps_the_operator_map(graph):
    graph.add(PlannerNode, cli_args=['--ros-args', '-r', '__node:=planner2'])
    r, w = os.pipe()
    keys = os.fdopen(r, 'r')
    user = graph.add(UserProxyNode, input_stream=keys, output_stream=io.StringIO(),
                     parameter_overrides=_p(mode='operator'))
    assert graph.spin_until(lambda: user._grid is not None, timeout=10)
    assert '/planner2/map' in user._map_subs
    cells, info = user._grid
    assert cells.shape == (info.height, info.width) and cells.size > 0
    os.close(w)
    user._reader.join(timeout=5)
    keys.close()
