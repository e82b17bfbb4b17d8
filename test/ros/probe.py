"""A recording node for tests: subscribes to topics and keeps every message it gets."""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
import yaml

LATCHED_DEEP = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
VOLATILE_DEEP = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.VOLATILE)

VOLATILE_TOPICS = ('planner/request', 'planner/reply', 'query/answer')


class Probe(Node):
    """``Probe(context=ctx, topics={'query/status': String, ...})``; ``got[topic]`` lists."""

    def __init__(self, topics: dict[str, Any], name: str = 'probe',
                 volatile: tuple[str, ...] = VOLATILE_TOPICS, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.got: dict[str, list] = {t: [] for t in topics}
        for topic, mtype in topics.items():
            qos = VOLATILE_DEEP if topic in volatile else LATCHED_DEEP
            self.create_subscription(mtype, topic, lambda m, t=topic: self.got[t].append(m),
                                     qos)
        self.pubs: dict[str, Any] = {}

    def publisher(self, topic: str, mtype: Any, qos: Any = None) -> Any:
        if topic not in self.pubs:
            self.pubs[topic] = self.create_publisher(mtype, topic, qos or VOLATILE_DEEP)
        return self.pubs[topic]

    def last(self, topic: str) -> Any:
        return self.got[topic][-1] if self.got[topic] else None


def query_status(probe: Probe) -> dict:
    """Return the last ``query/status`` the probe got, parsed ({} before the first)."""
    msg = probe.last('query/status')
    return yaml.safe_load(msg.data) if msg is not None else {}
