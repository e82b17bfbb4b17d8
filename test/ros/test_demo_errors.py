"""The demo's bad input and its waits: one line with the documented code, never a wait out."""

import os
import pathlib
import subprocess
import sys
import time

from conftest import DOMAIN_ID, worker_domain
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def demo(*argv, timeout=60, **env):
    """Run the demo as ``./run demo`` runs it; return the finished process."""
    return subprocess.run([sys.executable, '-m', 'pref_learning_ros.nodes.demo',
                           '--domain-id', str(DOMAIN_ID), *argv], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **env})


def test_an_unknown_scenario_is_one_line_exit_3():
    proc = demo('--scenario', 'nosuch')
    assert proc.returncode == 3
    assert proc.stderr.startswith('demo: error: unknown scenario')
    assert proc.stderr.count('\n') == 1 and 'Traceback' not in proc.stderr


@pytest.mark.parametrize('argv, message', [
    (['--iterations', '0'], '--iterations must be >= 1'),
    (['--timeout', '0'], '--timeout must be > 0'),
    (['--run', '-1'], '--run must be >= 0'),
    (['--think', '-2'], '--think must be >= 0'),
])
def test_out_of_range_options_are_usage_errors(argv, message):
    proc = demo(*argv)
    assert proc.returncode == 2 and 'Traceback' not in proc.stderr
    lines = proc.stderr.splitlines()                           # the usage, then one error line
    assert lines[0].startswith('usage: ') and lines[-1].endswith(f': error: {message}')


def test_a_node_that_dies_at_once_ends_the_demo_at_once(tmp_path):
    """A learner that exits at start-up is reported by name and code, not waited out."""
    for name, body in (('planner_node', 'exec sleep 60'),
                       ('learner_node', 'echo "learner_node: error: bad" >&2; exit 3'),
                       ('user_proxy_node', 'exec sleep 60')):
        exe = tmp_path / name
        exe.write_text(f'#!/bin/sh\n{body}\n')
        exe.chmod(0o755)
    t0 = time.monotonic()
    proc = demo('--exec-dir', str(tmp_path), '--timeout', '50')
    took = time.monotonic() - t0
    assert proc.returncode == 1
    assert '[demo] error: learner_node exited with code 3 before the session started' \
        in proc.stderr
    assert took < 25, f'the demo waited {took:.0f} s for a node that had ended'
    assert 'planner_node=' in proc.stdout                     # the others were stopped


def test_each_xdist_worker_has_a_domain_of_its_own():
    """``./run test`` runs two workers at once: their ROS tests must never hear each other."""
    assert worker_domain({'ROS_DOMAIN_ID': '7'}) == 7
    assert worker_domain({'ROS_DOMAIN_ID': '9', 'PREF_LEARNING_TEST_DOMAINS': '7,8'}) == 9
    assert worker_domain({'ROS_DOMAIN_ID': '7', 'PYTEST_XDIST_WORKER': 'gw1'}) == 8
    listed = {'PREF_LEARNING_TEST_DOMAINS': '7,30', 'ROS_DOMAIN_ID': '7'}
    assert [worker_domain({**listed, 'PYTEST_XDIST_WORKER': f'gw{k}'}) for k in range(3)] == \
        [7, 30, 9]
    assert os.environ['ROS_DOMAIN_ID'] == str(DOMAIN_ID)          # what child nodes inherit
