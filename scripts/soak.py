"""
Soak: 2,000 answers in one ROS 2 session; latency answer -> next query and learner memory.

Starts the planner, the learner (with a journaled ``session`` in a temporary folder, so every
answer is also written and fsynced) and the simulated proxy as processes, like
``nodes/demo.py``, on a private domain with localhost discovery. Prints the median (and p99)
of the learner's own answer -> next query time over the last 200 answers, and the learner's
RSS after the first 100 answers and at the end. Then, in the core alone, the cost of one
answer's posterior update at 2,000 answers: the incremental update against the full recompute
the learner did before (same process, same data).

    python scripts/soak.py [--answers 2000] [--domain-id N]

Not part of the test suite (it takes a minute or two).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np
from pref_learning_ros.core.methods import ALL_METHODS, DEFAULT_METHOD
import yaml


def _spawn(node, params, env, log_level):
    """Start one node process as the demo's runner does."""
    import subprocess

    from pref_learning_ros.nodes.process_runner import node_command
    return subprocess.Popen(node_command(node, params, log_level), env=env)


def _stop(procs):
    """SIGINT the node processes, then wait (kill what hangs), as the demo's runner does."""
    from pref_learning_ros.nodes.process_runner import NodeProcesses
    runner = NodeProcesses({})
    runner.procs = list(procs)
    return runner.stop()


def rss_kb(pid: int) -> int:
    with open(f'/proc/{pid}/status') as fh:
        for line in fh:
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    raise RuntimeError(f'no VmRSS for pid {pid}')


def ros_soak(n: int, domain: int, folder: str, method: str = DEFAULT_METHOD) -> dict:
    """Run the three nodes until ``n`` answers; return latencies per iteration and RSS."""
    from pref_learning_ros.nodes.process_runner import node_env as _env
    env = _env(domain)
    os.environ.update({k: env[k] for k in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_DOMAIN_ID')})
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    rclpy.init(domain_id=domain)
    node = Node('soak_monitor')
    lat: dict[int, float] = {}
    state = {'status': {}}

    def on_status(msg: String) -> None:
        st = yaml.safe_load(msg.data)
        state['status'] = st
        if 'answer_to_query_ms' in st and st.get('state') != 'done':
            lat.setdefault(int(st['iteration']), float(st['answer_to_query_ms']))

    node.create_subscription(String, 'query/status', on_status, QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    common = {'scenario': 'mobile-s', 'seed': 0, 'run': 0}
    procs = [_spawn('planner_node', {'scenario': 'mobile-s', 'start_goal_pair': 0}, env, 'warn'),
             _spawn('learner_node', {**common, 'method': method, 'max_iterations': n,
                                     'session': 'soak', 'journal_folder': folder,
                                     'answer_timeout': 0.0},
                    env, 'warn')]
    rss: dict[str, int] = {}
    t0 = time.monotonic()
    try:
        while not state['status'].get('query_id') and time.monotonic() - t0 < 120:
            rclpy.spin_once(node, timeout_sec=0.05)
        procs.append(_spawn('user_proxy_node', {**common, 'mode': 'simulated'}, env, 'warn'))
        while state['status'].get('state') != 'done' and time.monotonic() - t0 < 1800:
            rclpy.spin_once(node, timeout_sec=0.05)
            it = int(state['status'].get('iteration', 0))
            if it >= 100 and 'after_100' not in rss:
                rss['after_100'] = rss_kb(procs[1].pid)
        rss['end'] = rss_kb(procs[1].pid)
        final = state['status']
    finally:
        _stop(procs)
        node.destroy_node()
        rclpy.try_shutdown()
    return {'latency': lat, 'rss': rss, 'final': final, 'seconds': time.monotonic() - t0}


def core_update_cost(n: int, repeats: int = 50) -> tuple[float, float]:
    """Median ms of one answer's posterior update at ``n`` answers: incremental vs recompute."""
    from pref_learning_ros.core.learning import consistent, log_posterior, \
        log_posterior_from_violations
    from pref_learning_ros.environments import load_scenario
    from pref_learning_ros.experiments.simulation import build_bank, run_streams
    scen = load_scenario('mobile-s')
    bank = build_bank(scen, 0, scen.weight_space.sample(run_streams(0, 0).bank, 200))
    rng = np.random.default_rng(0)
    f = bank.features[bank.path_of]
    pairs = rng.integers(bank.size, size=(n, 2))
    pref, other = f[pairs[:, 0]], f[pairs[:, 1]]
    viol = (~consistent(bank.weights, pref[:-1], other[:-1], bank.sense)).sum(axis=0)
    inc, full = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        v = viol + ~consistent(bank.weights, pref[-1], other[-1], bank.sense)[0]
        a = log_posterior_from_violations(v, n, 0.85)
        inc.append(time.perf_counter() - t)
        t = time.perf_counter()
        b = log_posterior(bank.weights, pref, other, bank.sense, 0.85)
        full.append(time.perf_counter() - t)
    assert np.allclose(a, b, rtol=1e-12, atol=1e-12)
    return 1e3 * float(np.median(inc)), 1e3 * float(np.median(full))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--answers', type=int, default=2000)
    ap.add_argument('--method', default=DEFAULT_METHOD, choices=ALL_METHODS,
                    help=f'learner method (default: the node default, {DEFAULT_METHOD})')
    default_domain = int(os.environ.get('ROS_DOMAIN_ID') or 1 + os.getpid() % 100)
    ap.add_argument('--domain-id', type=int, default=default_domain)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        res = ros_soak(args.answers, args.domain_id, folder, args.method)
    final, lat = res['final'], res['latency']
    if final.get('state') != 'done' or final.get('iteration') != args.answers:
        print(f'[soak] session did not finish: {final}', file=sys.stderr)
        return 1
    last = [lat[k] for k in range(args.answers - 199, args.answers + 1) if k in lat]
    first = [lat[k] for k in range(1, 201) if k in lat]
    growth = 100.0 * (res['rss']['end'] / res['rss']['after_100'] - 1.0)
    print(f"[soak] {args.answers} answers in one session, {res['seconds']:.1f} s; journaled "
          '(fsync per answer)')
    print(f'[soak] answer -> next query, answers 1-200: median {np.median(first):.2f} ms '
          f'({len(first)} seen)')
    print(f'[soak] answer -> next query, last 200: median {np.median(last):.2f} ms, p99 '
          f'{np.percentile(last, 99):.2f} ms ({len(last)} seen; target median <= 15 ms)')
    print(f"[soak] learner RSS: {res['rss']['after_100']} kB after 100 answers, "
          f"{res['rss']['end']} kB after {args.answers}: {growth:+.1f} % (target <= 10 %)")
    inc, full = core_update_cost(args.answers)
    print(f'[soak] core, one posterior update at {args.answers} answers: incremental '
          f'{inc:.3f} ms vs full recompute {full:.3f} ms (x{full / inc:.0f})')
    ok = np.median(last) <= 15.0 and growth <= 10.0
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
