"""
The demo's ``LearnPreference`` client: one goal for the session, its feedback and result.

The demo sends the goal once planner and learner are heard (before the simulated user
starts), counts a feedback per answer, and checks the result (answers, weights) against the core
run like the topics. Without the built ``pref_learning_interfaces`` it says so in one line and
the demo runs on the topics alone.
"""

from __future__ import annotations

import time
from typing import Any, Optional


class DemoGoal:
    """Send one goal to ``/learner/learn`` and keep what comes back."""

    def __init__(self, node: Any, iterations: int) -> None:
        from msg_adapters import typed
        self.available = typed.available()
        self.feedback: list = []
        self.result: Optional[Any] = None
        self.accepted: Optional[bool] = None
        self._result_future: Optional[Any] = None
        if not self.available:
            print(f'[demo] {typed.MISSING}', flush=True)
            return
        from pref_learning_interfaces.action import LearnPreference
        from rclpy.action import ActionClient
        self.client = ActionClient(node, LearnPreference, '/learner/learn')
        self.goal = LearnPreference.Goal(max_questions=int(iterations), stop_threshold=-1.0)

    def send(self, spin: Any, timeout: float = 10.0) -> bool:
        """Send the goal; return whether the learner accepted it (spinning with ``spin``)."""
        if not self.available:
            return False
        end = time.monotonic() + timeout
        while not self.client.server_is_ready() and time.monotonic() < end:
            spin()
        fut = self.client.send_goal_async(self.goal, feedback_callback=lambda m:
                                          self.feedback.append(m.feedback))
        while not fut.done() and time.monotonic() < end:
            spin()
        self.accepted = fut.done() and fut.result().accepted
        if self.accepted:
            self._result_future = fut.result().get_result_async()
        print(f'[demo] LearnPreference goal {"accepted" if self.accepted else "NOT accepted"}'
              f' (max_questions {self.goal.max_questions})', flush=True)
        return bool(self.accepted)

    def wait(self, spin: Any, timeout: float = 5.0) -> Optional[Any]:
        """Spin until the result is in (or ``timeout``); return it."""
        f = self._result_future
        end = time.monotonic() + timeout
        while f is not None and not f.done() and time.monotonic() < end:
            spin()
        if f is not None and f.done():
            self.result = f.result().result
        return self.result

    def report(self, want_answers: list[str]) -> bool:
        """Print the result and whether it is the core run's; True when it is (or no action)."""
        if not self.available:
            return True
        r = self.result
        if r is None:
            print('[demo] LearnPreference: NO result', flush=True)
            return False
        same = list(r.answers) == want_answers and len(self.feedback) == len(want_answers) + 1
        print(f'[demo] LearnPreference result: {r.iterations} answers, {r.stop_reason}; '
              f'{len(self.feedback)} feedbacks; same answers as the core run_once: '
              f'{"yes" if same else "NO"}', flush=True)
        return same
