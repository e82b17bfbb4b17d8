"""
A learning session on top of ``Learner``: the open query, the budget and answer checks.

ROS-free, so the learner node stays thin: it parses a message, calls ``Session.submit`` and
publishes what comes back. The whole state follows from Ω and the answer history
(``Session.replay``), exactly like ``Learner.replay``.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

from pref_learning_ros.core.learning import Answer, Learner, NoQueryError, Query
from pref_learning_ros.core.stopping import stop_reason


class AnswerRejected(ValueError):
    """An answer that does not apply: unknown or stale query id, duplicate, no open query."""


class Session:
    """
    Ask until ``max_iterations`` answers or the learner may stop at ``stop_threshold``.

    ``stop_threshold`` 0 never stops early, so a session matches ``experiment.run_once``; else
    ``stopping.stop_reason`` says when (the project's learner: a chance below 1 in 10 of a path
    error above the threshold).
    """

    def __init__(self, learner: Learner, max_iterations: int, stop_threshold: float = 0.0):
        if max_iterations < 1:
            raise ValueError('max_iterations must be >= 1')
        if stop_threshold < 0:
            raise ValueError('stop_threshold must be >= 0')
        self.learner = learner
        self.max_iterations = int(max_iterations)
        self.stop_threshold = float(stop_threshold)
        self._answered = {a.query_id for a in learner.history}
        self.current: Optional[Query] = None
        self.reason = ''
        self._advance()

    @classmethod
    def replay(cls, learner: Learner, answers: Sequence[tuple[Optional[int], int]],
               max_iterations: int, stop_threshold: float = 0.0) -> 'Session':
        """Rebuild a session by applying ``answers`` (``(query id or None, choice)``)."""
        s = cls(learner, max_iterations, stop_threshold)
        for qid, choice in answers:
            s.submit(qid, choice)
        return s

    @property
    def iteration(self) -> int:
        return self.learner.iteration

    @property
    def done(self) -> bool:
        return self.current is None

    @property
    def open_regret(self) -> float:
        try:
            return self.learner.open_regret
        except NoQueryError:
            return 0.0

    def _advance(self) -> None:
        self.current, self.reason = None, ''
        if self.iteration >= self.max_iterations:
            self.reason = f'iteration budget of {self.max_iterations} reached'
            return
        try:
            why = (stop_reason(self.learner, self.stop_threshold)
                   if self.stop_threshold > 0 else None)
            if why:
                self.reason = why
                return
            self.current = self.learner.select()
        except NoQueryError as exc:
            self.reason = f'nothing to ask: {exc}'

    def check(self, query_id: Optional[int]) -> Query:
        """Return the open query an answer to ``query_id`` applies to; else ``AnswerRejected``."""
        if query_id is not None and query_id in self._answered:
            raise AnswerRejected(f'query {query_id} was already answered')
        q = self.current
        if q is None:
            raise AnswerRejected(f'no query is open ({self.reason or "not started"})')
        if query_id is not None and query_id != q.id:
            raise AnswerRejected(f'query {query_id} is not the current query ({q.id})')
        return q

    def submit(self, query_id: Optional[int], choice: int) -> Answer:
        """Apply an answer to the open query; raises ``AnswerRejected`` and changes nothing."""
        q = self.check(query_id)
        try:
            a = self.learner.answer(q.id, choice)
        except ValueError as exc:
            raise AnswerRejected(str(exc)) from None
        self._answered.add(a.query_id)
        self._advance()
        return a

    def undo(self, query_id: Optional[int] = None) -> Answer:
        """
        Take back the last answer: the learner is replayed from all answers but the last.

        ``query_id``, if given, must name the last answered query (so a repeated undo command
        cannot take back two answers). Raises ``AnswerRejected`` (and changes nothing) when
        there is no answer to undo or the id names another query.
        """
        hist = self.learner.history
        if not hist:
            raise AnswerRejected('nothing to undo: there is no answer to undo')
        last = hist[-1]
        if query_id is not None and query_id != last.query_id:
            raise AnswerRejected(f'undo names query {query_id}, the last answered is '
                                 f'{last.query_id}')
        self.learner = rebuild(self.learner, hist[:-1])
        self._answered.discard(last.query_id)
        self._advance()
        return last


def rebuild(learner: Any, history: Sequence[Answer]) -> Any:
    """Return a fresh learner of the same kind, settings and Ω that has replayed ``history``."""
    return learner.replayed(list(history))
