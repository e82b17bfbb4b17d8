"""
Latency of the typed interfaces across processes, on Mobile-S (|Ω| = 200).

Starts a planner and a learner as processes (``nodes/process_runner.py``, a private domain),
sends one ``LearnPreference`` goal from this process, answers every query through ``~/answer``
and measures per answer (target: median ≤ 20 ms each):

* service: ``~/answer`` call sent → reply received;
* action: the same call sent → the goal's next feedback received (the feedback of that answer).

The numbers include both executors and the next query's selection (the learner publishes the
feedback from inside the answer, after selecting the next query); ``~/status`` calls after the
session give the round trip alone, and the learner's own answer -> next query time (from
``query/status``) the work inside. Prints medians, the 90th percentile and the load average
(the machine is shared: quote the figures with the load)::

    ROS_DOMAIN_ID=11 .venv/bin/python benchmarks/bench_interfaces.py [--answers 40]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
sys.path.insert(0, ROOT)

import rclpy  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from pref_learning_ros.nodes.common import LATCHED  # noqa: E402, I100
from pref_learning_ros.nodes.process_runner import node_env, NodeProcesses  # noqa: E402
from std_msgs.msg import String  # noqa: E402
import yaml  # noqa: E402


def _pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--answers', type=int, default=40, help='answers (one session)')
    ap.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 11)))
    args = ap.parse_args(argv)
    from pref_learning_interfaces.action import LearnPreference
    from pref_learning_interfaces.srv import Answer, GetStatus
    env = node_env(args.domain)
    # a fresh session each run: the learner journals by default, and a journal left by an
    # earlier run of the same set-up would be resumed (or, finished, leave nothing to ask)
    env['PREF_LEARNING_STATE'] = tempfile.mkdtemp(prefix='bench-interfaces-state-')
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    procs = NodeProcesses(env)
    procs.start('planner_node', {})
    procs.start('learner_node', {'max_iterations': args.answers})
    rclpy.init()
    node = rclpy.create_node('bench_interfaces')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    service_ms: list[float] = []
    own = float('nan')
    status_ms: list[float] = []
    feedback_ms: list[float] = []
    try:
        feedback: list = []
        status: list[str] = []
        node.create_subscription(String, '/query/status', lambda m: status.append(m.data),
                                 LATCHED)
        answer = node.create_client(Answer, '/learner/answer')
        action = ActionClient(node, LearnPreference, '/learner/learn')

        def spin_until(done, timeout=60.0):
            end = time.monotonic() + timeout
            while not done() and time.monotonic() < end:
                ex.spin_once(timeout_sec=0.05)     # returns as soon as work is ready
            if not done():
                raise SystemExit(f'bench_interfaces: timed out ({procs.describe_exits()})')

        spin_until(lambda: answer.service_is_ready() and action.server_is_ready())
        goal = action.send_goal_async(
            LearnPreference.Goal(stop_threshold=-1.0),
            feedback_callback=lambda m: feedback.append((time.perf_counter(), m.feedback)))
        spin_until(goal.done)
        spin_until(lambda: feedback and feedback[-1][1].has_query, 120.0)   # Ω built
        for k in range(args.answers):
            qid, n = feedback[-1][1].query_id, len(feedback)
            t0 = time.perf_counter()
            f = answer.call_async(Answer.Request(query_id=qid, choice='AB'[k % 2]))
            replied: list[float] = []

            def seen(f=f, replied=replied, n=n):
                if f.done() and not replied:
                    replied.append(time.perf_counter())
                return bool(replied) and len(feedback) > n

            spin_until(seen)
            if not f.result().accepted:
                raise SystemExit(f'bench_interfaces: answer refused: {f.result().reason}')
            service_ms.append(1e3 * (replied[0] - t0))
            feedback_ms.append(1e3 * (feedback[n][0] - t0))
        get = node.create_client(GetStatus, '/learner/status')
        for _ in range(20):                     # the round trip alone: no learning work
            t0 = time.perf_counter()
            f = get.call_async(GetStatus.Request())
            spin_until(f.done)
            status_ms.append(1e3 * (time.perf_counter() - t0))
        spin_until(lambda: status and 'answer_to_query_ms_median' in yaml.safe_load(status[-1]))
        own = yaml.safe_load(status[-1])['answer_to_query_ms_median']
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        procs.stop()
    load = ' '.join(f'{x:.2f}' for x in os.getloadavg())
    print(f'Mobile-S |Ω|=200, {len(service_ms)} answers, two processes (load average {load})')
    for name, xs in (('~/answer call -> reply', service_ms),
                     ('~/answer call -> next LearnPreference feedback', feedback_ms)):
        print(f'  {name:48s} median {statistics.median(xs):7.2f} ms   p90 '
              f'{_pct(xs, 0.9):7.2f} ms   (target median <= 20 ms)')
    print(f'  {"~/status call -> reply (round trip, no learning)":48s} median '
          f'{statistics.median(status_ms):7.2f} ms')
    print(f"  the learner's own answer -> next query published (query/status) median {own:.2f} ms")
    return 0


if __name__ == '__main__':
    sys.exit(main())
