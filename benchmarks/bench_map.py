#!/usr/bin/env python3
"""
Benchmark the map environment on a map of Nav2's warehouse size, today's code against before.

The map (``test/map_helpers.nav2_warehouse``): 1,700 x 1,000 cells at 0.03 m, 51 x 30 m with
real-size racks (2.2 m deep, 3 m aisles), a dock, a cross aisle, six zones; planned at 0.25 m
with 8 headings, Ω of 200 weights. Each figure is measured in its own process (so each
process's peak memory is its own), for the current code and for the code before the map-speed
work (``test/previous_map_planner.py`` and per-pose ``path_to_msg``), in the same run:

- a new goal -> its first query published, over ROS (the learner node and a client in one
  process, the planner node in another; the client publishes ``goal_pose`` and waits for the
  new pair's ``query/summary``);
- ``pref-learning check`` on the scenario (load, lattice, both start-goal pairs' Ω);
- answer -> next query over ROS on a robot-given pair (client publish -> next
  ``query/summary``; the outputs of each estimate are let out between answers, as a person
  answering gives them time to);
- peak memory (max RSS) of every process.

Targets (issue 20): <= 2 s, <= 10 s, <= 30 ms median, <= 1 GB. Medians over ``--runs`` runs
(``--old-runs`` for the slow previous code); the load average is printed.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Optional

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, 'test'))

from map_helpers import nav2_warehouse_scenario  # noqa: E402

GOALS = ((34.7, 21.0), (43.5, 7.0), (-3.0, 22.0))     # rack aisle, charging, office (map frame)


def use_previous() -> None:
    """Swap in the code before the map-speed work: its planner and per-pose path messages."""
    from builtin_interfaces.msg import Time
    from msg_adapters.paths import path_to_msg
    import previous_map_planner
    import pref_learning_ros.environments.map.scenario as scenario
    import pref_learning_ros.nodes.learner_node as learner_node
    import pref_learning_ros.nodes.nav_outputs as nav_outputs

    def as_message(path, ns, frame):
        return path_to_msg(path, Time(sec=ns // 10 ** 9, nanosec=ns % 10 ** 9), frame)
    scenario.MapPlanner, scenario.PLAN_THREADS = previous_map_planner.MapPlanner, 1
    learner_node.path_to_bytes = nav_outputs.path_to_bytes = as_message


def child_check(scenario: str) -> dict:
    """Run ``pref-learning check`` in this process; return its time."""
    from pref_learning_ros.cli import main
    t0, c0 = time.perf_counter(), time.process_time()
    main(['check', '--scenario', scenario])
    return {'s': time.perf_counter() - t0, 'cpu_s': time.process_time() - c0}


def child_planner(scenario: str) -> None:
    """Run the planner node in this process (the ROS run's second process)."""
    from pref_learning_ros.nodes.planner_node import main
    main(['--ros-args', '-p', f'scenario:={scenario}'])


def child_ros(scenario: str, impl: str, goals: int, answers: int, domain: int) -> dict:
    """Time goals and answers: learner and client here, the planner in its own process."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from pref_learning_ros.nodes.learner_node import LearnerNode
    planner = subprocess.Popen([sys.executable, os.path.abspath(__file__), '--child', 'planner',
                                '--impl', impl, '--scenario', scenario],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    ex = SingleThreadedExecutor(context=ctx)
    learner = LearnerNode(context=ctx, parameter_overrides=[
        Parameter('scenario', value=scenario), Parameter('max_iterations', value=answers + 5)])
    client = Client(ctx)
    for n in (learner, client):
        ex.add_node(n)
    try:
        out = session(ex, client, learner, goals, answers)
        out['planner_rss_mib'] = peak_rss_mib(planner.pid)
        return out
    finally:
        planner.terminate()
        planner.wait(30)
        for n in (learner, client):
            ex.remove_node(n)
            n.destroy_node()
        rclpy.try_shutdown(context=ctx)


def peak_rss_mib(pid: int) -> float:
    """Return a running process's peak resident memory (``VmHWM``), MiB."""
    with open(f'/proc/{pid}/status') as fh:
        for line in fh:
            if line.startswith('VmHWM:'):
                return int(line.split()[1]) / 1024
    return float('nan')


class Client:
    """A node that sends goals and answers and notes when each query summary arrives."""

    def __new__(cls, ctx):
        from geometry_msgs.msg import PoseStamped
        from pref_learning_ros.nodes.common import LATCHED
        from rclpy.node import Node
        from std_msgs.msg import String
        import yaml
        node = Node('bench_client', context=ctx)
        node.summaries = []

        def got(msg):
            node.summaries.append((time.monotonic(), yaml.safe_load(msg.data)))
        node.create_subscription(String, 'query/summary', got, LATCHED)
        node.goal_pub = node.create_publisher(PoseStamped, 'goal_pose', 10)
        node.answer_pub = node.create_publisher(String, 'query/answer', 10)
        node.String, node.PoseStamped = String, PoseStamped
        return node


def spin_until(ex, done, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end and not done():
        ex.spin_once(timeout_sec=0.005)
    return bool(done())


def session(ex, client, learner, goals: int, answers: int) -> dict:
    """Wait for Ω, then time each new goal's first query and each answer's next query."""
    assert spin_until(ex, lambda: learner.session is not None, 900), 'Ω was not built'
    spin_until(ex, lambda: client.goal_pub.get_subscription_count() > 0, 30)
    first = learner.session.current.id          # the file pair's query: its summary came first
    assert spin_until(ex, lambda: any(d.get('query_id') == first for _, d in client.summaries),
                      60), 'the first query was not published'
    spin_until(ex, lambda: False, 0.5)
    goal_s, goal_cpu, answer_ms = [], [], []
    for k in range(goals):
        msg = client.PoseStamped()
        msg.header.frame_id = 'map'
        msg.pose.position.x, msg.pose.position.y = GOALS[k % len(GOALS)]
        msg.pose.orientation.w = 1.0
        n, t0, c0 = len(client.summaries), time.monotonic(), time.process_time()
        client.goal_pub.publish(msg)
        assert spin_until(ex, lambda: learner.nav.contexts is not None and
                          learner.nav.contexts.active == k + 1 and
                          arrived(client, n, learner) is not None, 600), f'goal {k} not asked'
        goal_s.append(arrived(client, n, learner) - t0)
        goal_cpu.append(time.process_time() - c0)      # CPU of every thread of the process
        spin_until(ex, lambda: False, 0.6)             # its mask, plan and markers go out
    for k in range(answers):
        q = learner.nav.contexts.current
        n, t0 = len(client.summaries), time.monotonic()
        client.answer_pub.publish(client.String(data=f'{q.id} {"AB"[k % 2]}'))
        assert spin_until(ex, lambda: arrived(client, n, learner) is not None, 60), \
            f'answer {k} unanswered'
        answer_ms.append(1e3 * (arrived(client, n, learner) - t0))
        spin_until(ex, lambda: False, 0.6)
    return {'goal_s': goal_s, 'goal_cpu_s': goal_cpu, 'answer_ms': answer_ms}


def arrived(client, n: int, learner) -> Optional[float]:
    """Return when the summary of the active pair's open query came (after the n-th), or None."""
    q = learner.nav.contexts.current if learner.nav.contexts is not None else None
    for t, doc in client.summaries[n:]:
        if q is not None and doc.get('query_id') == q.id:
            return t
    return None


def run_child(args, kind: str, impl: str, *extra: str) -> dict:
    """Run one measurement in a fresh process; return its figures and its peak memory."""
    cmd = [sys.executable, os.path.abspath(__file__), '--child', kind, '--impl', impl,
           '--scenario', args.scenario, *extra]
    out = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f'{kind}/{impl} failed:\n{out.stderr[-3000:]}')
    return json.loads(out.stdout.strip().splitlines()[-1])


def median(runs: list[dict], key: str) -> float:
    vals = [v for r in runs for v in (r[key] if isinstance(r[key], list) else [r[key]])]
    return statistics.median(vals)


def row(name: str, new: float, old: float, unit: str, target: float, fmt: str) -> str:
    ok = 'met' if new <= target else 'MISSED'
    return (f'{name:<34} {new:{fmt}} {unit:<3} {old:{fmt}} {unit:<3} {old / new:7.1f}x   '
            f'<= {target:g} {unit}: {ok}')


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--runs', type=int, default=3, help='runs of the current code (median)')
    ap.add_argument('--old-runs', type=int, default=1, help='runs of the previous code')
    ap.add_argument('--goals', type=int, default=3, help='new goals per ROS run')
    ap.add_argument('--answers', type=int, default=20, help='answers per ROS run')
    ap.add_argument('--child', choices=('check', 'ros', 'planner'), help=argparse.SUPPRESS)
    ap.add_argument('--impl', choices=('new', 'old'), default='new', help=argparse.SUPPRESS)
    ap.add_argument('--scenario', help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        if args.impl == 'old':
            use_previous()
        if args.child == 'planner':
            child_planner(args.scenario)
            return
        out = (child_check(args.scenario) if args.child == 'check' else
               child_ros(args.scenario, args.impl, args.goals, args.answers,
                         int(os.environ.get('ROS_DOMAIN_ID', '0'))))
        out['rss_mib'] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(json.dumps(out))
        return
    with tempfile.TemporaryDirectory() as tmp:
        args.scenario = str(nav2_warehouse_scenario(__import__('pathlib').Path(tmp)))
        report(args)


def report(args) -> None:
    load0 = os.getloadavg()
    figures = {}
    goals = {'new': str(args.goals), 'old': '1'}
    for impl, n in (('new', args.runs), ('old', args.old_runs)):
        figures[impl] = {
            'check': [run_child(args, 'check', impl) for _ in range(n)],
            'ros': [run_child(args, 'ros', impl, '--goals', goals[impl],
                              '--answers', str(args.answers)) for _ in range(n)]}
    new, old = figures['new'], figures['old']
    print('map 1700x1000 cells at 0.03 m (51 x 30 m, 2.2 m racks, 3 m aisles), planned at '
          '0.25 m x 8 headings, |Omega| = 200')
    print(f'current code: median of {args.runs} runs ({args.goals} goals, {args.answers} '
          f'answers each); previous: {args.old_runs} run(s) (1 goal)')
    print(f'{"figure":<34} {"current":>12} {"previous":>12} {"ratio":>8}   target')
    print(row('new goal -> first query (ROS)', median(new['ros'], 'goal_s'),
              median(old['ros'], 'goal_s'), 's', 2, '8.2f'))
    print(f'{"  (its CPU time, all threads)":<34} {median(new["ros"], "goal_cpu_s"):8.2f} s   '
          f'{median(old["ros"], "goal_cpu_s"):8.2f} s')
    print(row('pref-learning check', median(new['check'], 's'), median(old['check'], 's'),
              's', 10, '8.2f'))
    print(f'{"  (its CPU time, all threads)":<34} {median(new["check"], "cpu_s"):8.2f} s   '
          f'{median(old["check"], "cpu_s"):8.2f} s')
    print(row('answer -> next query (ROS), median', median(new['ros'], 'answer_ms'),
              median(old['ros'], 'answer_ms'), 'ms', 30, '8.1f'))
    rss_new = max(r.get(key, 0.0) for k in new.values() for r in k
                  for key in ('rss_mib', 'planner_rss_mib'))
    rss_old = max(r.get(key, 0.0) for k in old.values() for r in k
                  for key in ('rss_mib', 'planner_rss_mib'))
    print(row('peak memory, largest process', rss_new, rss_old, 'MiB', 1024, '8.0f'))
    load1 = os.getloadavg()
    print(f'load average (1 min) {load0[0]:.1f} at the start, {load1[0]:.1f} at the end, '
          f'5 min {load1[1]:.1f}, on {os.cpu_count()} cores')


if __name__ == '__main__':
    main()
