"""
Who may talk to a node: trusted publishers by node name, from the middleware's graph.

rclpy 7.1 (Jazzy) gives a subscription callback no publisher gid in its message info, so a
message cannot be tied to the node that sent it. What the middleware does report is every
publisher on a topic with its node name (``get_publishers_info_by_topic``). A trusted topic
is therefore accepted only while *every* publisher on it (seen now or in the last
``GRACE_S`` seconds) is a trusted node: a forger on the topic makes the node refuse, loudly,
rather than listen to it. ``docs/threat-model.md`` says what this does and does not stop.

Trust recovers: once every publisher on a topic that refused something is trusted again (the
intruder gone for ``GRACE_S``), ``recover`` gets back what was refused. A latched topic's
subscription is made anew, so its trusted writer delivers its latched message again; for a
volatile topic the node's ``on_trust_restored(topic)`` asks again (the learner re-publishes
its open query, so the answer that was refused is sent again). An empty pattern in a trust list
is an error at start (``check_patterns``): it would otherwise quietly mean "trust anyone".
"""

from __future__ import annotations

from fnmatch import fnmatchcase
import functools
import time
from typing import Any, Callable, Iterable, Sequence

from rclpy.qos import DurabilityPolicy

GRACE_S = 2.0       # an untrusted publisher keeps the topic refused this long after it left
RECOVER_S = 0.5     # how often a topic that refused something is checked for recovery


def full_name(namespace: str, name: str) -> str:
    """Return the fully qualified node name ``/ns/name``."""
    ns = namespace.rstrip('/')
    return f'{ns}/{name}' if ns else f'/{name}'


def untrusted(publishers: Iterable[str], patterns: Sequence[str]) -> list[str]:
    """Return the publisher names that match none of the ``fnmatch`` ``patterns``."""
    return sorted({p for p in publishers if not any(fnmatchcase(p, pat) for pat in patterns)})


class TopicTrust:
    """The trust state of one topic: its patterns and the untrusted publishers last seen."""

    def __init__(self, topic: str, patterns: Sequence[str]) -> None:
        self.topic = topic
        self.patterns = tuple(check_patterns(topic, patterns))
        self._seen: dict[str, float] = {}
        self.refused = 0           # messages refused since trust was last restored

    @property
    def is_open(self) -> bool:
        """Return True when no trust list is set: every publisher is accepted."""
        return not self.patterns

    def refusal(self, publishers: Iterable[str], now: float) -> str:
        """Return why a message must be refused now ('' to accept), given the publishers."""
        if self.is_open:
            return ''
        for name in untrusted(publishers, self.patterns):
            self._seen[name] = now
        self._seen = {n: t for n, t in self._seen.items() if now - t <= GRACE_S}
        if not self._seen:
            return ''
        names = ', '.join(sorted(self._seen)[:5])
        return (f'untrusted publisher(s) {names} on {self.topic}; trusted: '
                f"{', '.join(self.patterns)}")


def check_patterns(what: str, patterns: Sequence[str]) -> list[str]:
    """Return the trust patterns; ``ValueError`` for an empty one (it cannot name a node)."""
    out = list(patterns or [])
    if any(not isinstance(p, str) or not p.strip() for p in out):
        raise ValueError(f'{what}: an empty entry in a trust list {out!r} names no node (give '
                         "fully qualified names such as '/learner', or an empty list to trust "
                         'anyone)')
    return out


def publishers_of(node: Any, topic: str) -> list[str]:
    """Return the fully qualified names of the nodes publishing on ``topic`` now."""
    return [full_name(e.node_namespace, e.node_name)
            for e in node.get_publishers_info_by_topic(topic)]


def recover(node: Any) -> None:
    """Get back what a topic refused once its publishers are all trusted again (see above)."""
    for trust in list(getattr(node, '_trust', {}).values()):
        if not trust.refused or trust.refusal(publishers_of(node, trust.topic),
                                              time.monotonic()):
            continue
        trust.refused = 0
        node.get_logger().info(f'{trust.topic}: every publisher is trusted again; asking '
                               'for what was refused')
        latched = getattr(node, 'latched', None)          # nodes/replay.LatchedInputs
        for sub in [s for s in node.subscriptions if s.topic_name == trust.topic]:
            if latched is not None and sub in getattr(latched, '_subs', ()):
                latched.replay()                          # it re-creates its own
            elif sub.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL:
                kind, name, callback, qos = sub.msg_type, sub.topic_name, sub.callback, \
                    sub.qos_profile
                node.destroy_subscription(sub)      # a new reader gets the latched message
                node.create_subscription(kind, name, callback, qos)
        hook = getattr(node, 'on_trust_restored', None)
        if callable(hook):
            hook(trust.topic)


def _watch(node: Any) -> None:
    """Start the node's recovery check (once), on the first refusal."""
    if getattr(node, '_trust_timer', None) is None:
        def tick() -> None:
            try:
                recover(node)
            except Exception as exc:  # noqa: B902 - a failed check must not end the node
                node._reject('trust recovery', f'{type(exc).__name__}: {exc}')
        node._trust_timer = node.create_timer(RECOVER_S, tick)


def trusted(topic: str, param: str,
            what: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """
    Decorate a subscription callback: refuse its message unless every publisher is trusted.

    ``param`` names the string-array parameter (fnmatch patterns of fully qualified node
    names, empty: trust anyone) that ``GuardedNode`` declares for every such callback.
    """
    def wrap(fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def inner(self: Any, msg: Any, *args: Any) -> Any:
            trust = self.topic_trust(topic, param)
            if not trust.is_open:
                reason = trust.refusal(publishers_of(self, trust.topic), time.monotonic())
                if reason:
                    trust.refused += 1
                    _watch(self)
                    self._reject(what, reason)
                    return None
            return fn(self, msg, *args)
        inner.trust_param = param            # GuardedNode declares it at start-up
        return inner
    return wrap
