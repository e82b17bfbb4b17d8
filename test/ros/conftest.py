"""
In-process ROS 2 fixtures: a Context per test, nodes destroyed before shutdown.

Every test runs on a private ``ROS_DOMAIN_ID`` with localhost-only discovery, so runs on one
machine never hear each other, and each pytest-xdist worker on a domain of its own. rclpy is
expected to be installed (CI installs it); without it this whole folder is skipped
(``pytest.importorskip`` below) as a fallback.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
import tempfile
import time
from typing import Any, Callable

import pytest


def worker_domain(env: dict) -> int:
    """
    Return this test process's ``ROS_DOMAIN_ID``: one per pytest-xdist worker.

    Worker ``gwK`` takes entry K of ``PREF_LEARNING_TEST_DOMAINS`` (``./run test`` sets it),
    else ``ROS_DOMAIN_ID + K``; without xdist, ``ROS_DOMAIN_ID`` (or one from the pid), so a
    pytest process started beside the workers (the fuzz campaign) never takes a worker's domain.

    >>> worker_domain({'ROS_DOMAIN_ID': '7', 'PYTEST_XDIST_WORKER': 'gw1'})
    8
    >>> worker_domain({'PREF_LEARNING_TEST_DOMAINS': '7,30', 'PYTEST_XDIST_WORKER': 'gw1'})
    30
    """
    base = int(env.get('ROS_DOMAIN_ID') or 40 + os.getpid() % 20)
    worker = env.get('PYTEST_XDIST_WORKER')
    if worker is None:
        return base
    k = int(worker[2:]) if worker[2:].isdigit() else 0
    listed = [int(d) for d in env.get('PREF_LEARNING_TEST_DOMAINS', '').split(',') if d.strip()]
    return listed[k] if k < len(listed) else (base + k) % 102


os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(worker_domain(os.environ))  # child processes inherit it
# the learners' journals go to a folder of this test process, never the user's state folder
os.environ.setdefault('PREF_LEARNING_STATE', tempfile.mkdtemp(prefix='pref-learning-state-'))
DOMAIN_ID = int(os.environ['ROS_DOMAIN_ID'])

if os.environ.get('CI'):
    import rclpy  # CI installs the ROS wheels: a broken install must fail, not skip
else:
    rclpy = pytest.importorskip('rclpy')
from rclpy.executors import SingleThreadedExecutor  # noqa: E402


@dataclass
class Graph:
    """An executor plus the nodes of one test."""

    executor: Any
    context: Any
    nodes: list = field(default_factory=list)

    def add(self, factory: Callable[..., Any], **kwargs: Any) -> Any:
        node = factory(context=self.context, **kwargs)
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def remove(self, node: Any) -> None:
        """Take a node out of the test (a node that goes away: killed, crashed, stopped)."""
        self.executor.remove_node(node)
        self.nodes.remove(node)
        node.destroy_node()

    def spin_until(self, done: Callable[[], bool], timeout: float = 10.0) -> bool:
        """Spin in short slices until ``done()`` holds or ``timeout`` seconds pass."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if done():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return bool(done())

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)


@pytest.fixture
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    yield ctx
    rclpy.try_shutdown(context=ctx)


@pytest.fixture
def graph(context):
    ex = SingleThreadedExecutor(context=context)
    g = Graph(ex, context)
    yield g
    for node in g.nodes:
        ex.remove_node(node)
        node.destroy_node()
    ex.shutdown()
