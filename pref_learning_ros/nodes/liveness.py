"""
Whether the learner is there, for the operator's clients (the console and the terminal).

The learner publishes ``query/status`` with a DDS liveliness lease (``STATUS_QOS``: automatic
liveliness, asserted by its middleware every ``2/3`` of ``STATUS_LEASE_S`` whatever its
callbacks are doing). A client watches the topic with ``WATCH_QOS`` (a longer lease it
requests): a killed or stopped learner is reported by the middleware's liveliness event within
``WATCH_LEASE_S`` (about 0.3-0.6 s measured), which no heartbeat of one second could do. A
learner that is alive but silent (its executor stuck) is caught by its heartbeat instead: no
status for ``stale_s`` seconds. Subscribers that ask for no lease (``ros2 topic echo``, the
probes of the tests) still match ``STATUS_QOS``; a learner that offers no lease is judged by
its heartbeat alone.
"""

from __future__ import annotations

import time
from typing import Callable, Optional

from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks, UnsupportedEventTypeError
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from std_msgs.msg import String

STATUS_LEASE_S = 0.15           # offered by the learner's status publisher
WATCH_LEASE_S = 0.6             # requested by the clients (>= offered, so they match)
GRACE_S = 0.5                   # an answer waits this long for a lapse to end before refusal
STALE_S = 5.0                   # no status for this long: the learner is not responding


def _profile(lease: float) -> QoSProfile:
    return QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL,
                      liveliness=LivelinessPolicy.AUTOMATIC,
                      liveliness_lease_duration=Duration(seconds=lease))


STATUS_QOS = _profile(STATUS_LEASE_S)     # the learner's query/status (latched, with a lease)
WATCH_QOS = _profile(WATCH_LEASE_S)


class Presence:
    """
    The verdict on the learner from liveliness counts and heartbeats (ROS-free, clock given).

    ``alive()`` is ``None`` before anything was heard of a learner, ``True`` while one is
    there, ``False`` once it has gone (``reason`` says how).
    """

    def __init__(self, stale_s: float = STALE_S) -> None:
        self.stale_s = float(stale_s)
        self.live_writers = 0
        self.leased = False          # some learner offered a lease: its loss is reported
        self.last_status: Optional[float] = None
        self.reason = ''

    def liveliness(self, alive_count: int) -> None:
        self.live_writers = int(alive_count)
        self.leased = self.leased or alive_count > 0

    def status(self, now: float) -> None:
        self.last_status = now

    def alive(self, now: float) -> Optional[bool]:
        if self.leased and self.live_writers == 0:
            self.reason = f'the learner has stopped (no sign of it for {WATCH_LEASE_S:g} s)'
            return False
        if self.last_status is not None and now - self.last_status > self.stale_s:
            self.reason = f'the learner has not reported for {now - self.last_status:.0f} s'
            return False
        if self.live_writers > 0 or self.last_status is not None:
            self.reason = ''
            return True
        self.reason = 'no learner heard yet'
        return None


class LearnerWatch:
    """
    Watch ``query/status`` of ``node`` and call ``on_change(alive, reason)`` on each change.

    The node still reads the status's content on its own subscription; it calls ``heard()``
    for each status it accepts, which feeds the heartbeat check.
    """

    def __init__(self, node: Node, on_change: Callable[[Optional[bool], str], None],
                 stale_s: float = STALE_S, topic: str = 'query/status') -> None:
        self.presence = Presence(stale_s)
        self.node, self.on_change, self.topic = node, on_change, topic
        self._said: tuple = ('unset',)
        self.since = time.monotonic()
        try:
            self.sub = node.create_subscription(
                String, topic, lambda msg: self.heard(), WATCH_QOS,
                event_callbacks=SubscriptionEventCallbacks(liveliness=self._liveliness))
        except UnsupportedEventTypeError:       # an rmw without the event: heartbeats only
            self.sub = None
        self.timer = node.create_timer(0.1, self._check)

    @property
    def alive(self) -> Optional[bool]:
        return self.presence.alive(time.monotonic())

    @property
    def reason(self) -> str:
        self.presence.alive(time.monotonic())
        return self.presence.reason

    def _liveliness(self, info) -> None:
        self.node.get_logger().debug(f'liveliness: {info.alive_count} alive, '
                                     f'{info.not_alive_count} not')
        self.presence.liveliness(info.alive_count)
        self._check()

    def heard(self) -> None:
        self.presence.status(time.monotonic())
        self._check()

    def _prefix(self, info) -> bytes:
        return bytes(info.endpoint_gid)[:12]       # the DDS participant's GUID prefix

    def _only_in_this_process(self) -> bool:
        """
        Return True when every status publisher lives in this process (one participant).

        Within one participant Fast DDS renews a writer's liveliness only when it writes, so a
        learner in the same process (the in-process tests) lapses between its heartbeats
        though it is there; it is judged by its presence in the graph instead.
        """
        node = self.node
        pubs = node.get_publishers_info_by_topic(self.topic)
        own = [self._prefix(e) for e in node.get_subscriptions_info_by_topic(self.topic)
               if e.node_name == node.get_name() and e.node_namespace == node.get_namespace()]
        return bool(pubs and own) and all(self._prefix(e) == own[0] for e in pubs)

    def _check(self) -> None:
        p = self.presence
        if p.leased and p.live_writers == 0 and self._only_in_this_process():
            p.live_writers = 1
        alive = self.presence.alive(time.monotonic())
        said = (alive, self.presence.reason)
        if said != self._said:
            if alive is not self._said[0]:
                self.since = time.monotonic()
            self._said = said
            self.on_change(alive, self.presence.reason)
