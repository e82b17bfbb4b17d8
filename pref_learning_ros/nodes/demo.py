"""
The Quick start demo: three ROS 2 nodes as separate processes, a simulated user on Mobile-S.

``python -m pref_learning_ros.nodes.demo`` starts the planner, learner and user-proxy nodes as
processes on a private ``ROS_DOMAIN_ID`` with localhost discovery, runs a 10-query session,
prints each query (what differs between A and B), the answer and the path error after it, and
the median time from an answer arriving at the learner to the next query being published. It
then checks the session against the core's ``run_once`` with the same seed, stops the nodes
(also on Ctrl-C) and exits 0 when everything went right.

Exit codes (``EXIT_*``, as ``pref-learning``'s): 0 the session ran and matched the core run, 1
it did not (a node exited early, no finished session within ``--timeout``, a mismatch), 2 a
usage error, 3 an unknown or invalid scenario. Every wait watches the node processes: a node
that ends early ends the demo at once, with its name and exit code.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Optional

import numpy as np

from .process_runner import node_env, NodeProcesses

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INPUT = 0, 1, 2, 3


def parse_args(argv: Optional[list[str]] = None) -> argparse.Namespace:
    """Read the demo's options."""
    ap = argparse.ArgumentParser(prog='python -m pref_learning_ros.nodes.demo',
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--scenario', default='mobile-s')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--run', type=int, default=0, help='run index (start-goal pair = run %% n)')
    ap.add_argument('--iterations', type=int, default=10)
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID, else one from the pid)')
    ap.add_argument('--timeout', type=float, default=120.0, help='seconds for the session')
    ap.add_argument('--log-level', default='warn', help='log level of the three nodes')
    ap.add_argument('--exec-dir', default=None,
                    help='start the installed node executables from this folder (e.g. a '
                         'colcon install/<pkg>/lib/<pkg>) instead of python -m')
    ap.add_argument('--think', type=float, default=0.0,
                    help="the simulated user's seconds before each answer")
    args = ap.parse_args(argv)
    for name, low in (('iterations', 1), ('seed', 0), ('run', 0)):
        if getattr(args, name) < low:
            ap.error(f'--{name} must be >= {low}')
    if not args.timeout > 0:
        ap.error('--timeout must be > 0')
    if not args.think >= 0:
        ap.error('--think must be >= 0')
    if args.domain_id is not None and not 0 <= args.domain_id <= 101:
        ap.error('--domain-id must be in 0..101')
    return args


def wait_for_session(monitor, ex, nodes: NodeProcesses, end: float, timeout: float) -> bool:
    """Spin the monitor until the learner is done and every query is printed, or time is up."""
    done_at = None
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
        st = monitor.status or {}
        if st.get('state') == 'done':
            done_at = done_at or time.monotonic()
            if monitor.all_printed():
                return True
            if time.monotonic() - done_at > 5.0:     # give up waiting for stragglers
                monitor.show(final=True)
                return True
        if nodes.any_exited():
            print(f'[demo] error: {nodes.describe_exits()} before the session finished',
                  file=sys.stderr)
            return False
    print(f'[demo] error: no finished session within {timeout:g} s', file=sys.stderr)
    return False


def wait_for_nodes(monitor, ex, nodes: NodeProcesses, end: float) -> bool:
    """Spin until the monitor hears planner and learner; False if a node ends or time is up."""
    while time.monotonic() < end and not monitor.ready():
        ex.spin_once(timeout_sec=0.05)
        if nodes.any_exited():
            print(f'[demo] error: {nodes.describe_exits()} before the session started',
                  file=sys.stderr)
            return False
    if not monitor.ready():
        print('[demo] error: the planner and the learner were not heard within --timeout',
              file=sys.stderr)
    return monitor.ready()


def run_session(args: argparse.Namespace, scen, pair: int, domain: int, env: dict):
    """
    Start the nodes beside a monitor, run one session, stop the nodes.

    Planner and learner first; the simulated user only once the monitor hears both (it holds
    query 1, latched, and the planner answers its requests), so that the monitor sees the
    whole session. Returns (monitor, finished, interrupted, exit codes).
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from .demo_action import DemoGoal
    from .monitor_node import MonitorNode

    rclpy.init(domain_id=domain)
    monitor = MonitorNode(scen, args.seed, args.run)
    ex = SingleThreadedExecutor()
    ex.add_node(monitor)
    monitor.goal = DemoGoal(monitor, args.iterations)   # early: the learner must discover it
    common = {'scenario': args.scenario}
    nodes = NodeProcesses(env, args.log_level, args.exec_dir)
    nodes.start('planner_node', {**common, 'start_goal_pair': pair})
    nodes.start('learner_node', {**common, 'seed': args.seed, 'run': args.run,
                                 'max_iterations': args.iterations})
    ok, interrupted = False, False
    end = time.monotonic() + args.timeout
    try:
        if wait_for_nodes(monitor, ex, nodes, end):
            monitor.goal.send(lambda: ex.spin_once(timeout_sec=0.05))   # LearnPreference
            nodes.start('user_proxy_node', {**common, 'mode': 'simulated', 'seed': args.seed,
                                            'run': args.run, 'answer_delay': args.think})
            ok = wait_for_session(monitor, ex, nodes, end, args.timeout)
            monitor.goal.wait(lambda: ex.spin_once(timeout_sec=0.05))
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
        print('\n[demo] interrupted: stopping the nodes', flush=True)
    finally:
        codes = nodes.stop(signalled=interrupted)
        ex.remove_node(monitor)
        monitor.destroy_node()
        rclpy.try_shutdown()
    names = ', '.join(f'{n}={c}' for n, c in zip(nodes.names, codes))
    print(f'[demo] nodes stopped ({names})', flush=True)
    return monitor, ok, interrupted, codes


def compare_with_core(args: argparse.Namespace, scen, monitor) -> bool:
    """Print the learner's figures and whether the session matches the core ``run_once``."""
    from pref_learning_ros.experiments.simulation import run_once, SimulationConfig

    st = monitor.status
    print(f"[demo] learner: {st.get('reason')}; open regret {st.get('open_regret'):.4g}")
    median = st.get('answer_to_query_ms_median')
    if median is not None:
        print(f'[demo] median time from an answer arriving to the next query published: '
              f'{median:.2f} ms (measured by the learner from the middleware reception time of '
              f'each answer; {st.get("iteration", 0) - 1} answers, |Omega|={scen.bank_size})')
    rec = run_once(scen, SimulationConfig(seed=args.seed, iterations=args.iterations),
                   args.run, derived=True)      # the proxy's answers: core.derived_answers
    want = [f'{k + 1}:{a}' for k, a in enumerate(rec['answers'])]
    errs = [monitor.errors.get(k + 1, np.nan) for k in range(len(rec['path_error']))]
    same_answers = [monitor.answers.get(k + 1) for k in range(len(want))] == want
    same_errors = bool(np.allclose(errs, rec['path_error'], rtol=1e-9, atol=1e-12))
    print(f'[demo] same answers as the core run_once: {"yes" if same_answers else "NO"}; '
          f'same path errors: {"yes" if same_errors else "NO"}')
    goal = getattr(monitor, 'goal', None)
    return same_answers and same_errors and (goal is None or goal.report(want))


def main(argv: Optional[list[str]] = None) -> int:
    """Run the demo; exit 0 when the session ran, stopped cleanly and matched the core."""
    args = parse_args(argv)
    domain = args.domain_id
    if domain is None:
        domain = int(os.environ.get('ROS_DOMAIN_ID') or 1 + os.getpid() % 100)
    env = node_env(domain, with_source=args.exec_dir is None)
    os.environ.update({k: env[k] for k in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_DOMAIN_ID')})

    from pref_learning_ros.environments import load_scenario
    from pref_learning_ros.errors import ScenarioError

    try:
        scen = load_scenario(args.scenario)
    except ScenarioError as exc:
        print(f'demo: error: {exc}', file=sys.stderr)
        return EXIT_INPUT
    pair = args.run % len(scen.start_goal_pairs)
    print(f'[demo] {scen.name}: start-goal pair {pair}, seed {args.seed}, run {args.run}, '
          f'{args.iterations} queries; ROS_DOMAIN_ID={domain}, localhost discovery',
          flush=True)
    monitor, ok, interrupted, codes = run_session(args, scen, pair, domain, env)
    clean = all(c == 0 for c in codes)
    if interrupted:
        return EXIT_OK if clean else EXIT_FAILED
    if not ok:
        return EXIT_FAILED
    return EXIT_OK if compare_with_core(args, scen, monitor) and clean else EXIT_FAILED


if __name__ == '__main__':
    sys.exit(main())
