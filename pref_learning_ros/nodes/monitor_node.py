"""
Monitor node: watches a learning session and prints each query, its answer and the path error.

It subscribes to ``query/summary`` (what differs between A and B), ``query/status`` (the
answers so far, the learner's latency figures) and ``weights`` (each estimate). For every
estimate it asks the planner, over ``planner/request`` with its own request id, for the
optimal path, and scores that path against the simulated user's true weights (the same
``true_weights(scenario, seed, run)`` as the user proxy). ``nodes/demo.py`` runs it beside the
three nodes; ``python -m pref_learning_ros.nodes.monitor_node`` runs it on its own next to a
session started any other way (parameters ``scenario``, ``seed``, ``run``).
"""

from __future__ import annotations

import functools
import os
import sys
from typing import Any, Callable, Optional, TextIO

from msg_adapters import decode_reply, encode_request, msg_to_matrix, parse_status, parse_summary
from pref_learning_ros.core.metrics import path_error
from pref_learning_ros.core.model import utility
from pref_learning_ros.environments import Scenario
from pref_learning_ros.experiments.simulation import true_weights
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, String
import yaml

from .common import declare_scenario_streams, run_node

# Deeper than the nodes' latched depth 1, so that a busy monitor loses fewer samples.
DEEP = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.TRANSIENT_LOCAL)
VOLATILE_DEEP = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.VOLATILE)


# What a malformed message raises on its way through the adapters and YAML (OverflowError:
# ``int(.inf)``; RecursionError: deep nesting), all counted, none ending the monitor.
MALFORMED = (ValueError, TypeError, KeyError, AttributeError, IndexError, yaml.YAMLError,
             ArithmeticError, RecursionError)


Callback = Callable[['MonitorNode', Any], None]


def guarded(callback: Callback) -> Callback:
    """Make a subscription callback log and count a malformed message instead of crashing."""
    @functools.wraps(callback)
    def wrapper(self: 'MonitorNode', msg: Any) -> None:
        try:
            callback(self, msg)
        except MALFORMED as exc:
            self.rejected += 1
            self.get_logger().warning(f'{callback.__name__}: ignored a malformed message: '
                                      f'{type(exc).__name__}: {exc}')
    return wrapper


def differs_text(doc: dict[str, Any]) -> str:
    """Say what differs between A and B from a summary's ``differs`` mapping."""
    parts = [f'{name} {a:g} vs {b:g}' for name, (a, b) in doc.get('differs', {}).items()]
    return ', '.join(parts) if parts else 'nothing'


def query_lines(k: int, query: Optional[dict], answer: Optional[str],
                error: Optional[float]) -> str:
    """Format query ``k``, its answer and the path error after it (``(not seen)`` if missing)."""
    return (f"query {k}: A and B differ in {differs_text(query) if query else '(not seen)'}\n"
            f"  answer: {answer if answer is not None else '(not seen)'}\n"
            f"  path error after {k} answer{'s' if k > 1 else ''}: "
            f"{'(not seen)' if error is None else f'{error:.4f}'}")


class MonitorNode(Node):
    """Record the queries, answers and path errors of one session and print them in order."""

    def __init__(self, scenario: Optional[Scenario] = None, seed: int = 0, run: int = 0,
                 out: Optional[TextIO] = None, **kwargs: Any) -> None:
        super().__init__('demo_monitor', **kwargs)
        if scenario is None:
            scenario, seed, run = declare_scenario_streams(
                self, 'the scenario of the session', 'run index of the simulated user')
        self.scenario, self.out = scenario, out or sys.stdout
        self.w_u = true_weights(scenario, seed, run)
        pair = run % len(scenario.start_goal_pairs)
        best = scenario.planner(pair).optimal_path(self.w_u)
        self.u_star = best.utility(self.w_u, scenario.sense)
        self.queries: dict[int, dict] = {}
        self.answers: dict[int, str] = {}
        self.errors: dict[int, float] = {}
        self.status: Optional[dict] = None
        self.printed = 0
        self.rejected = 0                               # malformed messages ignored
        self.request_prefix = f'monitor-{os.getpid()}-{id(self):x}.'  # our replies only
        self.create_subscription(String, 'query/summary', self.on_summary, DEEP)
        self.create_subscription(String, 'query/status', self.on_status, DEEP)
        self.create_subscription(Float64MultiArray, 'weights', self.on_estimate, DEEP)
        self.reply_sub = self.create_subscription(Float64MultiArray, 'planner/reply',
                                                  self.on_reply, VOLATILE_DEEP)
        self.request_pub = self.create_publisher(Float64MultiArray, 'planner/request',
                                                 VOLATILE_DEEP)

    def ready(self) -> bool:
        """Say whether query 1 is here and the planner is connected both ways."""
        return (1 in self.queries and self.reply_sub.get_publisher_count() > 0
                and self.request_pub.get_subscription_count() > 0)

    def all_printed(self) -> bool:
        """Say whether every answered query of the session has been printed."""
        return self.printed >= (self.status or {}).get('iteration', 0)

    def show(self, final: bool = False) -> None:
        """
        Print query k, its answer and the path error after it, strictly in order.

        State topics are latched with depth 1, so a sample can be superseded before this
        monitor reads it; at the end (``final``), whatever was not seen is printed as such.
        """
        while self.printed < len(self.answers):
            k = self.printed + 1
            have = k in self.queries and k in self.answers and k in self.errors
            if not (have or final):
                return
            print(query_lines(k, self.queries.get(k), self.answers.get(k), self.errors.get(k)),
                  file=self.out, flush=True)
            self.printed = k

    @guarded
    def on_summary(self, msg: String) -> None:
        """Keep the first summary of each query."""
        doc = parse_summary(msg)
        if doc.get('query_id') is not None:
            self.queries.setdefault(int(doc['query_id']), doc)
        self.show()

    @guarded
    def on_status(self, msg: String) -> None:
        """Read the answer history (``AB...``, answer k for query k) and report rejections."""
        st = parse_status(msg)                          # a mapping, its counts integers >= 0
        self.status = st
        for k, ab in enumerate(str(st.get('answers') or ''), start=1):
            self.answers.setdefault(k, f'{k}:{ab}')
        last = str(st.get('last', ''))
        if last.startswith('rejected'):
            print(f'  learner {last}', file=self.out, flush=True)
        self.show()

    @guarded
    def on_estimate(self, msg: Float64MultiArray) -> None:
        """Ask the planner (over ROS, by request id) for the path of each estimate."""
        tag, _, w = msg_to_matrix(msg, self.scenario.feature_names)
        if tag.startswith('estimate '):
            k = int(tag.split()[-1])
            self.request_pub.publish(encode_request(f'{self.request_prefix}{k}', w,
                                                    self.scenario.feature_names))

    @guarded
    def on_reply(self, msg: Float64MultiArray) -> None:
        """Score the planner's path for estimate k against the user's true weights."""
        reply = decode_reply(msg, self.scenario.feature_names)
        if reply.request_id.startswith(self.request_prefix) and not reply.error:
            k = int(reply.request_id[len(self.request_prefix):])
            u = float(utility(reply.paths[0].features, self.w_u, self.scenario.sense))
            self.errors.setdefault(k, path_error(u, self.u_star))
        self.show()


def main(args: Optional[list[str]] = None) -> None:
    """Run the monitor on its own (``--ros-args -p scenario:=... -p seed:=... -p run:=...``)."""
    run_node(MonitorNode, args)


if __name__ == '__main__':
    main()
