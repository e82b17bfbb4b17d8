"""
Restart check: is a subscriber restarted after SIGKILL reached by a long-lived publisher.

A publisher process sends a 20 kB ``std_msgs/String`` every 2 ms on a private domain. A
subscriber process is started, waits for its first sample, lives a random 0-0.5 s more and is
killed with SIGKILL; then the next one starts, ``--restarts`` times. A subscriber that hears
nothing within ``--timeout`` seconds is *deaf*. Both processes are set up either like a node of
this package (``nodes/transport.py``: loopback UDP, no shared memory) or with rmw_fastrtps's
own LOCALHOST transports (shared memory and UDP), and the script runs both, one after the
other, so the two counts come from one run on one machine:

    python scripts/restart_check.py [--restarts 60] [--timeout 15] [--domain-id N]

Not part of the test suite (about five minutes). It exits 1 when the package's transport had a
deaf restart.
"""

from __future__ import annotations

import argparse
import os
import random
import select
import subprocess
import sys
import time

from pref_learning_ros.nodes.process_runner import node_env

_COMMON = """
import os, sys, time
from pref_learning_ros.nodes.transport import loopback_transport
if os.environ.get('CHECK_MODE') == 'package':
    assert loopback_transport() is None, 'the package transport was not applied'
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.VOLATILE)
rclpy.init()
"""
_PUBLISHER = _COMMON + """
node = rclpy.create_node('restart_check_publisher')
pub = node.create_publisher(String, 'restart_check', QOS)
payload = String(data='x' * 20000)
node.create_timer(0.002, lambda: pub.publish(payload))
rclpy.spin(node)
"""
_SUBSCRIBER = _COMMON + """
node = rclpy.create_node('restart_check_subscriber')
t0 = time.monotonic()
seen = []
def heard(msg):
    if not seen:
        print(f'{time.monotonic() - t0:.3f}', flush=True)
    seen.append(1)
node.create_subscription(String, 'restart_check', heard, QOS)
rclpy.spin(node)
"""


def run(mode: str, restarts: int, timeout: float, domain_id: int, seed: int) -> tuple:
    """Return (deaf restarts, seconds to the first sample of each heard one) for ``mode``."""
    env = dict(node_env(domain_id), CHECK_MODE=mode)
    if mode == 'rmw':
        env['PREF_LEARNING_ROS_SHM'] = '1'
    rng = random.Random(seed)
    pub = subprocess.Popen([sys.executable, '-c', _PUBLISHER], env=env)
    deaf, heard = 0, []
    try:
        time.sleep(2.0)
        for _ in range(restarts):
            sub = subprocess.Popen([sys.executable, '-c', _SUBSCRIBER], env=env,
                                   stdout=subprocess.PIPE, text=True)
            ready, _, _ = select.select([sub.stdout], [], [], timeout)
            if ready:
                heard.append(float(sub.stdout.readline()))
            else:
                deaf += 1
            time.sleep(rng.uniform(0.0, 0.5))
            sub.kill()
            sub.wait()
    finally:
        pub.kill()
        pub.wait()
    return deaf, heard


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--restarts', type=int, default=60)
    ap.add_argument('--timeout', type=float, default=15.0)
    ap.add_argument('--domain-id', type=int, default=40 + os.getpid() % 50)
    ap.add_argument('--seed', type=int, default=1)
    args = ap.parse_args()
    worst = 0
    for mode, label in (('package', 'the nodes of this package (loopback UDP)'),
                        ('rmw', 'rmw_fastrtps LOCALHOST (shared memory + UDP)')):
        deaf, heard = run(mode, args.restarts, args.timeout, args.domain_id, args.seed)
        median = sorted(heard)[len(heard) // 2] if heard else float('nan')
        print(f'{label}: {deaf} of {args.restarts} restarted subscribers heard nothing in '
              f'{args.timeout:g} s; median time to the first sample {median:.2f} s', flush=True)
        if mode == 'package':
            worst = deaf
    return 1 if worst else 0


if __name__ == '__main__':
    sys.exit(main())
