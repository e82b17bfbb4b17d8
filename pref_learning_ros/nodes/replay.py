"""
Latched inputs that come back after a flood: re-subscribe, and transient local sends them again.

A latched topic is read through a queue of depth 1: a flood of junk on it (from any node on the
domain) overwrites the real sample before the node reads it, and the real publisher never sends
it again. The simulated user then waited for features it had lost, and the session stalled
after the flood had ended. ``LatchedInputs`` holds such subscriptions; once the junk has stopped
(``QUIET_S``) and the node still waits, ``replay`` re-creates them, and every publisher's last
sample is delivered again as to a late joiner.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable

QUIET_S = 0.5        # no rejected input for this long: the flood is over
REPLAY_EVERY_S = 2.0  # at most one re-subscription per this many seconds


class LatchedInputs:
    """Latched subscriptions of one node that can be re-created to replay their last samples."""

    def __init__(self, node: Any, specs: list[tuple[Any, str, Callable[[Any], None], Any]]
                 ) -> None:
        self._node, self._specs = node, specs
        self._subs = [node.create_subscription(*spec) for spec in specs]
        self._t_junk = -math.inf
        self._t_replay = -math.inf
        self.replays = 0

    def junk(self) -> None:
        """Note that an input was rejected just now (a flood may be going on)."""
        self._t_junk = time.monotonic()

    def due(self) -> bool:
        """Say whether junk came, has stopped, and no replay was made since."""
        now = time.monotonic()
        return (self._t_junk > self._t_replay and now - self._t_junk >= QUIET_S
                and now - self._t_replay >= REPLAY_EVERY_S)

    def replay(self) -> None:
        """Re-create every subscription: each publisher's latched sample comes again."""
        for sub in self._subs:
            self._node.destroy_subscription(sub)
        self._subs = [self._node.create_subscription(*spec) for spec in self._specs]
        self._t_replay = time.monotonic()
        self.replays += 1
