"""The Nav2 hand-off node against a Nav2 test double (FollowPath, ComputePathToPose), processes."""

import os
import subprocess
import sys

from conftest import DOMAIN_ID
from geometry_msgs.msg import PoseStamped
from nav2_double import build_double, double_env, SERVER, start, stop
from nav_msgs.msg import Path as PathMsg
import numpy as np
from pref_learning_ros.nodes.nav2_handoff import NO_NAV2, path_gap
from probe import LATCHED_DEEP, Probe
import pytest
from std_msgs.msg import String
from std_srvs.srv import Trigger
import yaml

HANDOFF = [sys.executable, '-m', 'pref_learning_ros.nodes.nav2_handoff', '--ros-args']


@pytest.fixture(scope='module')
def env():
    try:
        build_double()
    except Exception as exc:  # noqa: B902 - a missing build tool: say it, fail in CI
        if os.environ.get('CI'):
            raise
        pytest.skip(f'the Nav2 test double does not build here: {exc}')
    return double_env(DOMAIN_ID)


@pytest.fixture
def procs():
    running = []
    yield running
    for p in running:
        stop(p)


def _line(n=11, y=0.0):
    msg = PathMsg()
    msg.header.frame_id = 'map'
    for k in range(n):
        p = PoseStamped()
        p.header.frame_id = 'map'
        p.pose.position.x, p.pose.position.y = 0.5 * k, y
        p.pose.orientation.w = 1.0
        msg.poses.append(p)
    return msg


def _session(graph, procs, env, server_args=None, params=None):
    if server_args is not None:
        procs.append(start([sys.executable, str(SERVER), *server_args], env))
    args = [a for k, v in (params or {}).items() for a in ('-p', f'{k}:={v}')]
    procs.append(start(HANDOFF + args, env))
    probe = graph.add(Probe, topics={'nav2_handoff/status': String})
    probe.publisher('plan', PathMsg, LATCHED_DEEP).publish(_line())
    events = lambda: [yaml.safe_load(m.data) for m in probe.got['nav2_handoff/status']]  # noqa
    assert graph.spin_until(lambda: events()[:1] and events()[0]['event'] == 'ready', 30), \
        procs[-1].poll()
    return probe, events


def _trigger(graph, probe):
    client = probe.create_client(Trigger, '/nav2_handoff/hand_off')
    assert graph.spin_until(client.service_is_ready, 20)
    graph.spin_for(0.3)                           # the latched plan reaches the node
    f = client.call_async(Trigger.Request())
    assert graph.spin_until(f.done, 20)
    return f.result()


def test_follow_path_on_done_accepted_feedback_succeeded(graph, procs, env):
    probe, events = _session(graph, procs, env, ['--follow', 'succeed', '--feedback', '3'])
    graph.spin_for(0.3)
    probe.publisher('query/status', String, LATCHED_DEEP).publish(String(data='{state: done}'))
    assert graph.spin_until(lambda: events()[-1]['event'] == 'succeeded', 20), events()
    kinds = [e['event'] for e in events()]
    assert kinds[0] == 'ready' and kinds[-1] == 'succeeded'
    assert sorted(kinds[1:-1]) == ['accepted', 'feedback', 'feedback', 'feedback']
    fb = [e for e in events() if e['event'] == 'feedback']
    assert [e['distance_to_goal'] for e in fb] == [11.0, 10.0, 9.0]
    assert events()[-1]['sent'] == 1 and events()[-1]['feedback'] == 3


@pytest.mark.parametrize('behaviour', ['abort', 'reject'])
def test_follow_path_aborted_or_rejected(graph, procs, env, behaviour):
    probe, events = _session(graph, procs, env, ['--follow', behaviour, '--feedback', '0'])
    r = _trigger(graph, probe)
    assert r.success and r.message == 'sent a FollowPath goal (11 poses) to follow_path'
    want = 'aborted' if behaviour == 'abort' else 'rejected'
    assert graph.spin_until(lambda: events()[-1]['event'] == want, 20), events()
    last = events()[-1]
    if behaviour == 'abort':
        assert (last['error_code'], last['error_msg']) == (404, 'stuck (double)')
    else:
        assert last['reason'] == 'follow_path rejected the goal'


def test_no_server_is_one_clear_refusal(graph, procs, env):
    probe, events = _session(graph, procs, env, None, {'server_timeout': 0.5})
    r = _trigger(graph, probe)
    assert not r.success
    assert r.message == 'no FollowPath action server on follow_path (waited 0.5 s)'
    assert graph.spin_until(lambda: events()[-1]['event'] == 'refused')
    assert 'no server' in [e['event'] for e in events()]


@pytest.mark.parametrize('offset,agrees', [(0.0, True), (1.0, False)])
def test_compare_with_compute_path_to_pose(graph, procs, env, offset, agrees):
    probe, events = _session(graph, procs, env, ['--offset', str(offset)],
                             {'mode': 'compare', 'tolerance': 0.5})
    r = _trigger(graph, probe)
    assert r.success and 'ComputePathToPose goal' in r.message
    assert graph.spin_until(lambda: events()[-1]['event'] == 'succeeded', 20), events()
    last = events()[-1]
    assert last['agrees'] is agrees and last['nav2_poses'] == 21
    assert last['gap_max_m'] == pytest.approx(offset, abs=1e-6)


def test_without_nav2_msgs_the_node_says_so_in_one_line():
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID))
    r = subprocess.run(HANDOFF, env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 7
    assert r.stderr.strip().splitlines()[-1] == f'nav2_handoff: error: {NO_NAV2}'


def test_path_gap():
    ours = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    mean, worst = path_gap(ours, np.array([[0.5, 1.0], [2.0, 0.5], [3.0, 0.0]]))
    assert (mean, worst) == (pytest.approx(2.5 / 3), 1.0)     # between poses: to the segment
    assert path_gap(ours[:1], np.array([[3.0, 4.0]])) == (5.0, 5.0)
