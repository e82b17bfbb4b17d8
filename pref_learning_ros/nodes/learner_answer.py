"""
The learner's one way in for an answer: ``take_answer`` (topic, services and action share it).

``query/answer`` (the text grammar), ``~/answer``, ``~/undo`` and the ``LearnPreference`` action
all end in ``LearnerNode.take_answer(query_id, choice, source)``, which journals, applies and
publishes exactly as the topic always did, and returns an ``Outcome`` instead of only writing
the verdict on ``query/status``: a service reply or a test reads it directly.
"""

from __future__ import annotations

import time
from typing import Callable, NamedTuple, Optional

from msg_adapters import rejection_hint
from pref_learning_ros.core.session import AnswerRejected

from .learner_support import LETTERS


class Outcome(NamedTuple):
    """What became of one answer: taken or not, why not, and the query open afterwards."""

    accepted: bool
    reason: str                       # '' when accepted
    next_query_id: Optional[int]      # the open query after the answer (None: none is open)


WORD = {0: 'A', 1: 'B', 2: 'same', None: 'undo'}


class AnswerTaking:
    """Mixin of ``LearnerNode``: ``take_answer`` and the journal-first apply and undo."""

    answer_listeners: list[Callable[[Outcome], None]]

    def open_query_id(self) -> Optional[int]:
        """Return the id of the query open now (plain session or robot-given pair), or None."""
        if self.nav is not None and self.nav.owns_answers:
            c = self.nav.contexts
            q = None if c is None else c.current
            return None if q is None else q.id
        s = self.session
        return s.current.id if s is not None and s.current is not None else None

    def take_answer(self, query_id: Optional[int], choice: Optional[int], source: str,
                    t0: Optional[int] = None, text: Optional[str] = None,
                    hint: str = '') -> Outcome:
        """
        Take one answer (``choice`` 0 A, 1 B, 2 same, ``None`` undo) from ``source``.

        Every refusal is counted and said on ``query/status`` (``rejected <what>: <reason>``)
        and changes nothing; ``hint`` (the topic's how-to-answer line) is appended to a
        refusal by the plain session.
        """
        what = f'answer {text!r}' if text is not None else \
            f"answer '{'' if query_id is None else f'{query_id} '}{WORD[choice]}'"
        pairs = self.nav is not None and self.nav.owns_answers   # goal_pose: answers and undo
        try:
            if pairs:
                note = self.nav.on_answer(query_id, choice, source)
                if t0 is not None and self.nav.contexts.current is not None:
                    self.latencies_ms.append(1e-6 * (time.time_ns() - t0))   # query is out
                self.accepted, self.ack = self.accepted + 1, self.nav.last_ack
                self._note(note)
                return self._told(Outcome(True, '', self.open_query_id()))
            if self.session is None:
                raise AnswerRejected(self.failed or 'no query yet: Ω is still being built')
            if choice is None:
                self._undo(query_id, source)
            else:
                self._apply(query_id, choice, source)
        except ValueError as exc:               # AnswerRejected and the pairs' refusals
            reason = str(exc)
            plain = hint and self.session is not None and not pairs    # as the topic said it
            self._reject(what, f'{reason}; {hint}' if plain else reason)
            return Outcome(False, reason, self.open_query_id())
        self._after_answer(t0)
        return self._told(Outcome(True, '', self.open_query_id()))

    def _told(self, out: Outcome) -> Outcome:
        for listener in list(getattr(self, 'answer_listeners', ())):
            listener(out)
        return out

    def topic_hint(self) -> str:
        """Return the how-to-answer line for a refused ``query/answer`` text."""
        return rejection_hint(self.answer_sub.topic_name, self.open_query_id())

    def _apply(self, qid: Optional[int], choice: int, source: str) -> None:
        """Apply, journal (durably), then acknowledge; a failed write takes the answer back."""
        a = self.session.submit(qid, choice)
        try:
            self._journal('answer', a, source)
        except OSError as exc:
            self.session.undo()
            raise AnswerRejected(f'the journal cannot be written ({exc}); answer not taken')
        self.accepted += 1
        self.ack = f'{a.query_id}:{LETTERS[a.choice]}'
        self._last = f'accepted {self.ack}'

    def _undo(self, qid: Optional[int], source: str) -> None:
        """Journal the undo first, then replay all but the last answer."""
        hist = self.session.learner.history
        if not hist or (qid is not None and qid != hist[-1].query_id):
            self.session.undo(qid)              # raises AnswerRejected with the reason
        try:
            self._journal('undo', hist[-1], source)
        except OSError as exc:
            raise AnswerRejected(f'the journal cannot be written ({exc}); undo not done')
        a, self.accepted = self.session.undo(), self.accepted + 1
        self.ack = f'{a.query_id}:undo'
        self._last = f'undid the answer to query {a.query_id}; asking it again'
