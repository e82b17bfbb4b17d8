"""
The Nav2 test double for ``test_nav2_handoff.py``: a test-only ``nav2_msgs`` and its server.

``nav2_msgs/`` under ``test/nav2_double/`` has the field layout of Nav2 Jazzy's FollowPath and
ComputePathToPose. It is built once, with ``scripts/build_interfaces.py``, into
``<venv>/build/nav2_msgs_double/install`` (``.ci/run`` builds it before the suite; otherwise the
first test that needs it does), and only processes started with ``runtime_env`` see it: it is
never installed into the venv or anywhere a real Nav2 could be shadowed.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
import signal
import subprocess
import sys

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
SOURCE = ROOT / 'test' / 'nav2_double' / 'nav2_msgs'
INSTALL = Path(sys.prefix) / 'build' / 'nav2_msgs_double' / 'install'
CHECK = 'from nav2_msgs.action import ComputePathToPose, FollowPath; FollowPath.Goal()'
SERVER = HERE / 'nav2_double_server.py'


def _build_module():
    spec = importlib.util.spec_from_file_location('build_interfaces',
                                                  ROOT / 'scripts' / 'build_interfaces.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def build_double() -> Path:
    """Build the double (once; cached by its sources' hash); raise ``BuildError`` if not."""
    bi = _build_module()
    bi.build(Path(sys.prefix), source=SOURCE, install=INSTALL, check=CHECK)
    return INSTALL


def double_env(domain_id: int) -> dict:
    """Return the environment of a process that sees the double (and a private domain)."""
    env = _build_module().runtime_env(INSTALL)
    env.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONUNBUFFERED='1')
    env['PYTHONPATH'] = os.pathsep.join([str(ROOT), env.get('PYTHONPATH', '')])
    return env


def start(cmd: list, env: dict) -> subprocess.Popen:
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def stop(proc: subprocess.Popen, timeout: float = 5.0) -> None:
    """SIGINT, wait, and kill only what hangs (rclpy may spin on after SIGINT)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()
