"""
Start and stop node processes: ``python -m pref_learning_ros.nodes.<node>`` or installed scripts.

No ROS import here: the runner only builds each process's environment (a private
``ROS_DOMAIN_ID``, localhost discovery) and command line (``--ros-args -p name:=value``), and
stops the processes with SIGINT, so that every node shuts down cleanly.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from typing import Any, Optional

NODES = ('planner_node', 'learner_node', 'user_proxy_node')
SOURCE_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def node_env(domain_id: int, with_source: bool = True,
             base: Optional[dict[str, str]] = None) -> dict[str, str]:
    """
    Return the environment of a node process on a private domain with localhost discovery.

    With ``with_source`` the nodes import this very source tree (``PYTHONPATH`` first).

    >>> env = node_env(42, with_source=False, base={})
    >>> env['ROS_DOMAIN_ID'], env['ROS_AUTOMATIC_DISCOVERY_RANGE']
    ('42', 'LOCALHOST')
    """
    env = dict(os.environ if base is None else base)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['PYTHONUNBUFFERED'] = '1'
    if with_source:
        env['PYTHONPATH'] = os.pathsep.join(p for p in (SOURCE_ROOT, env.get('PYTHONPATH')) if p)
    return env


def node_command(node: str, params: dict[str, Any], log_level: str = 'warn',
                 exec_dir: Optional[str] = None) -> list[str]:
    """
    Return the command line that starts ``node`` with ``params`` as ``-p`` arguments.

    >>> node_command('learner_node', {'seed': 3}, exec_dir='/opt/lib')
    ['/opt/lib/learner_node', '--ros-args', '--log-level', 'warn', '-p', 'seed:=3']
    """
    if exec_dir:
        cmd = [os.path.join(exec_dir, node)]
    else:
        cmd = [sys.executable, '-m', f'pref_learning_ros.nodes.{node}']
    cmd += ['--ros-args', '--log-level', log_level]
    for k, v in params.items():
        cmd += ['-p', f'{k}:={v}']
    return cmd


class NodeProcesses:
    """The node processes of one session, started in order and stopped together."""

    def __init__(self, env: dict[str, str], log_level: str = 'warn',
                 exec_dir: Optional[str] = None) -> None:
        self.env, self.log_level, self.exec_dir = env, log_level, exec_dir
        self.names: list[str] = []
        self.procs: list[subprocess.Popen] = []

    def start(self, node: str, params: dict[str, Any]) -> None:
        """Start one node process."""
        cmd = node_command(node, params, self.log_level, self.exec_dir)
        self.procs.append(subprocess.Popen(cmd, env=self.env))
        self.names.append(node)

    def any_exited(self) -> bool:
        """Say whether a node process has ended (they should run until stopped)."""
        return any(p.poll() is not None for p in self.procs)

    def exited(self) -> list[tuple[str, int]]:
        """Return ``(name, exit code)`` of every node process that has ended."""
        return [(n, p.returncode) for n, p in zip(self.names, self.procs)
                if p.poll() is not None]

    def describe_exits(self) -> str:
        """Say which node processes ended and how, e.g. ``learner_node exited with code 3``."""
        return '; '.join(f'{n} exited with code {c}' for n, c in self.exited())

    def stop(self, timeout: float = 10.0, signalled: bool = False) -> list[Optional[int]]:
        """
        SIGINT every node (they shut down cleanly), then wait; kill only what hangs.

        After a Ctrl-C the nodes (same process group) already have their SIGINT: give them a
        moment before sending one of our own. Returns the exit codes (None: killed).
        """
        if signalled:
            grace = time.monotonic() + 3.0
            while time.monotonic() < grace and self.any_running():
                time.sleep(0.05)
        for p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        end = time.monotonic() + timeout
        codes: list[Optional[int]] = []
        for p in self.procs:
            try:
                codes.append(p.wait(timeout=max(0.1, end - time.monotonic())))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
                codes.append(None)
        return codes

    def any_running(self) -> bool:
        """Say whether a node process is still running."""
        return any(p.poll() is None for p in self.procs)
