"""
The ``LearnPreference`` action of the learner (``~/learn``): one session of questions.

The goal sets the session's budget (``max_questions``, at most the node's ``max_iterations``)
and stop threshold; answers keep arriving the usual ways (``~/answer``, ``~/undo``,
``query/answer``), all through ``LearnerNode.take_answer``, and every accepted one publishes a
feedback (iteration, open query, open regret, estimate) from inside that call. The result is the
learned weights, the best path in Ω under them, the answers and why the session stopped: with
the same seed and answers it is the core ``run_once``'s. One goal at a time: a second goal while
one is active is rejected, and the reason is said on ``query/status`` and the log (an action
goal response carries no text). Cancel ends the session (no query stays open, ``state: done``,
reason ``canceled``), journals a ``cancel`` line in a durable session, and the goal ends
canceled with the result so far; a next goal opens the session again where it stopped.
"""

from __future__ import annotations

import time
from typing import Any, Optional

from msg_adapters import path_to_msg
from pref_learning_ros.core.journal import Entry
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future

from .learner_support import LETTERS

CANCELED = 'canceled by the LearnPreference client'
PAIRS = ('a robot-given start-goal pair is open (goal_pose): its answers are taken through '
         '~/answer, ~/undo and query/answer, not followed by LearnPreference')
TICK_S = 0.05


class LearnAction:
    """The action server and its one active goal."""

    def __init__(self, node: Any) -> None:
        from pref_learning_interfaces.action import LearnPreference
        self.node = node
        self.Action = LearnPreference
        self.active = False
        self._goal: Any = None
        if not hasattr(node, 'answer_listeners'):
            node.answer_listeners = []
        node.answer_listeners.append(self.on_outcome)
        self.server = ActionServer(node, LearnPreference, '~/learn', self.execute,
                                   goal_callback=self.on_goal,
                                   cancel_callback=lambda _: CancelResponse.ACCEPT)

    def refusal(self, goal: Any) -> Optional[str]:
        """Return why ``goal`` cannot start now, or None."""
        node = self.node
        if self.active:
            return 'a LearnPreference goal is already active: one at a time, cancel it first'
        if node.failed:
            return f'the learner failed: {node.failed}'
        if goal.max_questions > node.max_iterations:
            return (f"max_questions {goal.max_questions} is above the learner's "
                    f'max_iterations {node.max_iterations}')
        if self._pairs():
            return PAIRS
        if goal.use_start_goal:
            return ('start and goal in the goal are not taken yet: give them on initialpose '
                    'and goal_pose (map scenarios)')
        return None

    def on_goal(self, goal: Any) -> GoalResponse:
        reason = self.refusal(goal)
        if reason is not None:
            self.node._reject('LearnPreference goal', reason)
            return GoalResponse.REJECT
        self.active = True
        return GoalResponse.ACCEPT

    async def _tick(self) -> None:
        fut = Future()
        timer = self.node.create_timer(TICK_S, lambda: fut.done() or fut.set_result(True))
        await fut
        self.node.destroy_timer(timer)

    async def execute(self, gh: Any) -> Any:
        """Wait for Ω, apply the goal's settings, then feed back until done or canceled."""
        node = self.node
        try:
            while node.session is None and not node.failed and not gh.is_cancel_requested:
                await self._tick()
            if node.session is None:                    # failed or canceled while building
                return self._end(gh, node.failed or CANCELED, canceled=not node.failed)
            self._start(gh.request)
            self._goal = gh
            self.feedback()
            while not node.failed and node.session is not None and not node.session.done \
                    and not gh.is_cancel_requested and not self._pairs():
                await self._tick()
            if node.session is None or self._pairs():
                why = node.failed or (PAIRS if self._pairs() else 'the session ended')
                return self._end(gh, why, canceled=False, abort=True)
            if gh.is_cancel_requested and not node.session.done:
                self._cancel()
                return self._end(gh, CANCELED, canceled=True)
            return self._end(gh, node.session.reason, canceled=False)
        finally:
            self._goal, self.active = None, False

    def _start(self, goal: Any) -> None:
        node, s = self.node, self.node.session
        s.max_iterations = int(goal.max_questions) or node.max_iterations
        s.stop_threshold = float(goal.stop_threshold) if goal.stop_threshold >= 0 \
            else node.stop_threshold
        was = s.current
        s._advance()                    # the same open query (select keeps it) or none
        if s.current is not was:
            node._after_answer()        # publishes the new state (query reopened, or done)

    def _cancel(self) -> None:
        """End the session: journal ``cancel``, close the open query, publish done."""
        node, s = self.node, self.node.session
        q = s.current
        if node.journal is not None and q is not None and not (
                node.nav is not None and node.nav.owns_answers):
            node.journal.append(Entry('cancel', q.id, time=time.time(), source='action ~/learn'))
        s.current, s.reason = None, CANCELED
        node._last = f'{CANCELED} at query {q.id if q else None}'
        node._after_answer()

    def on_outcome(self, out: Any) -> None:
        """Every accepted answer: a feedback to the active goal (called from take_answer)."""
        if self._goal is not None and self.node.session is not None:
            self.feedback()

    def feedback(self) -> None:
        s = self.node.session
        q = s.current
        est = s.learner.estimate() if s.iteration > 0 else []
        self._goal.publish_feedback(self.Action.Feedback(
            iteration=s.iteration, has_query=q is not None, query_id=q.id if q else 0,
            open_regret=float(s.open_regret), estimate=list(map(float, est))))

    def result(self, reason: str) -> Any:
        node, s = self.node, self.node.session
        res = self.Action.Result(feature_names=list(node.names), stop_reason=reason)
        if s is None:
            return res
        w = s.learner.estimate()
        res.learned_weights = [float(v) for v in w]
        res.answers = [f'{a.query_id}:{LETTERS[a.choice]}' for a in s.learner.history]
        res.iterations = s.iteration
        bank = node.bank
        res.preferred_path = path_to_msg(bank.paths[bank.best_path(w)],
                                         node.get_clock().now().to_msg(), node.frame_id)
        return res

    def _pairs(self) -> bool:
        nav = self.node.nav
        return nav is not None and nav.owns_answers

    def _end(self, gh: Any, reason: str, canceled: bool, abort: bool = False) -> Any:
        res = self.result(reason)
        if canceled:
            gh.canceled()
        elif abort or self.node.session is None:
            gh.abort()
        else:
            gh.succeed()
        return res
