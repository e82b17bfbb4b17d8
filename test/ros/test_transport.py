"""
The nodes' DDS transport: loopback UDP instead of shared memory, unless the user chose otherwise.

``nodes/transport.py`` says why (a Fast DDS 2.14 bug leaves a process restarted after SIGKILL
deaf to long-lived writers over shared memory); ``scripts/restart_check.py`` measures it.
"""

import doctest
import os
import subprocess
import sys
import time

from conftest import DOMAIN_ID
from pref_learning_ros.nodes import transport
from pref_learning_ros.nodes.common import private_discovery
from pref_learning_ros.nodes.process_runner import node_command, node_env, NodeProcesses
from pref_learning_ros.nodes.transport import loopback_transport, OPT_OUT, PROFILE
from probe import Probe
import pytest
from std_msgs.msg import String

LOCAL = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'ROS_DOMAIN_ID': '7'}


def test_doctests_run():
    result = doctest.testmod(transport, verbose=False)
    assert result.attempted >= 2 and result.failed == 0


def test_a_plain_localhost_fast_dds_node_gets_the_loopback_profile(tmp_path):
    for rmw in (None, 'rmw_fastrtps_cpp', 'rmw_fastrtps_dynamic_cpp'):
        env = dict(LOCAL, **({'RMW_IMPLEMENTATION': rmw} if rmw else {}))
        assert loopback_transport(env, cwd=str(tmp_path)) is None
        assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'
        assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == PROFILE == \
            env['FASTDDS_DEFAULT_PROFILES_FILE']
        assert env['ROS_DOMAIN_ID'] == '7'
        before = dict(env)                  # a child process inherits it: no change, no warning
        assert loopback_transport(env, cwd=str(tmp_path)) and env == before
        assert private_discovery(env, warn=lambda s: None) == []
    assert os.path.isfile(PROFILE)
    assert private_discovery(dict(LOCAL, ROS_AUTOMATIC_DISCOVERY_RANGE='SYSTEM_DEFAULT'),
                             warn=lambda s: None)          # SYSTEM_DEFAULT alone still warns


@pytest.mark.parametrize('extra, words', [
    ({OPT_OUT: '1'}, OPT_OUT),
    ({'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}, 'rmw_cyclonedds_cpp'),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}, 'SUBNET'),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'OFF'}, 'OFF'),
    ({'ROS_STATIC_PEERS': '10.0.0.2'}, 'ROS_STATIC_PEERS'),
    ({'ROS_LOCALHOST_ONLY': '1'}, 'ROS_LOCALHOST_ONLY'),
    ({'FASTRTPS_DEFAULT_PROFILES_FILE': '/etc/mine.xml'}, 'FASTRTPS_DEFAULT_PROFILES_FILE'),
    ({'FASTDDS_DEFAULT_PROFILES_FILE': '/etc/mine.xml'}, 'FASTDDS_DEFAULT_PROFILES_FILE'),
])
def test_any_choice_of_the_user_leaves_the_environment_as_it_is(tmp_path, extra, words):
    env = dict(LOCAL, **extra)
    before = dict(env)
    reason = loopback_transport(env, cwd=str(tmp_path))
    assert reason and words in reason
    assert env == before


def test_a_profile_in_the_working_directory_is_the_users(tmp_path):
    (tmp_path / 'DEFAULT_FASTRTPS_PROFILES.xml').write_text('<dds/>')
    env = dict(LOCAL)
    assert 'DEFAULT_FASTRTPS_PROFILES.xml' in loopback_transport(env, cwd=str(tmp_path))
    assert env == LOCAL


def test_a_missing_profile_is_said_and_changes_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(transport, 'PROFILE', str(tmp_path / 'gone.xml'))
    env, said = dict(LOCAL), []
    assert 'is missing' in loopback_transport(env, cwd=str(tmp_path), warn=said.append)
    assert env == LOCAL and len(said) == 1 and 'gone.xml is missing' in said[0]


def _mapped_shm_ports(pid):
    with open(f'/proc/{pid}/maps') as f:
        return sum('fastrtps_port' in line for line in f)


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='reads /proc/<pid>/maps')
def test_a_node_process_uses_no_shared_memory_and_is_heard_by_localhost_peers(graph):
    """The planner maps no Fast DDS port unless opted out; a LOCALHOST probe hears both."""
    labels = {'default': {}, 'opt_out': {OPT_OUT: '1'}}
    probe = graph.add(Probe, topics={f'planner_{k}/status': String for k in labels})
    procs = {}
    try:
        for label, extra in labels.items():
            env = dict(node_env(DOMAIN_ID), **extra)
            cmd = node_command('planner_node', {'scenario': 'mobile-s'}, 'warn')
            cmd[-2:-2] = ['-r', f'__node:=planner_{label}']
            procs[label] = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL)
        assert graph.spin_until(lambda: all(probe.got.values()), timeout=60), \
            {k: len(v) for k, v in probe.got.items()}
        time.sleep(0.5)
        assert _mapped_shm_ports(procs['default'].pid) == 0
        assert _mapped_shm_ports(procs['opt_out'].pid) > 0      # the measure can fail
    finally:
        nodes = NodeProcesses(node_env(DOMAIN_ID))       # SIGINT, then kill what hangs
        nodes.procs = list(procs.values())
        nodes.stop()
