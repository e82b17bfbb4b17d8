"""
One belief over Ω shared by many start-goal pairs (query contexts) on one map.

Every context plans the *same* sampled weights for its own start and goal, so an answer given on
one pair is a statement about those weights that holds on every pair: which of two feature rows
the user prefers, or that they are about the same. The active pair's learner is the node's
learner (same kind and settings: a bank ``Learner`` or a ``LookaheadLearner``) built on the
active pair's bank by ``core.carry.on_bank``: the answers given on other pairs enter it as
feature rows, the answers on the active pair are its history. Without a learner to follow, the
contexts use the p-model maximum-regret ``Learner``. The state follows from the banks and the
answers, so undo is a replay of all but the last answer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Sequence

import numpy as np
from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.carry import on_bank, row_answers
from pref_learning_ros.core.learning import Answer, Learner, NoQueryError, Query
from pref_learning_ros.core.queries import RowAnswer


@dataclass(frozen=True)
class PairAnswer:
    """An answer on context ``context``: path A's and B's features and the choice (``row``)."""

    context: int
    query_id: int
    row: RowAnswer

    @property
    def choice(self) -> int:
        return self.row.choice


class PairContexts:
    """Answers across pairs, the active pair's bank, learner and open query."""

    def __init__(self, weights: np.ndarray, p: float = 0.85, form: str = 'excess',
                 learner: Optional[Any] = None, max_answers: Optional[int] = None,
                 stop_threshold: float = 0.0):
        """
        Follow ``learner``'s kind and settings on every pair (None: p-model maximum regret).

        ``p`` and ``form`` are only the default learner's; a given learner keeps its own.
        ``max_answers`` counts the answers of the whole session (every pair): once reached,
        nothing more is asked on any pair. ``stop_threshold`` (> 0) stops asking on the active
        pair once its open regret is below it, as a plain session does; a new pair asks again.
        """
        self.weights = np.asarray(weights, dtype=float)
        self.p, self.form = float(p), form
        self.template = learner
        self.banks: list[Bank] = []
        self.answers: list[PairAnswer] = []
        self.learner: Optional[Any] = None         # the active pair's learner
        self.current: Optional[Query] = None
        self.max_answers, self.stop_threshold = max_answers, float(stop_threshold)
        self.reason = ''                         # why nothing is asked (current is None)
        self._next_id = 1

    def seed(self, bank: Bank, answers: Sequence[Answer], first_id: int) -> None:
        """Take the answers a plain session gave on ``bank`` as context 0."""
        self._check(bank)
        self.banks.append(bank)
        if self.template is None:
            self.template = Learner(bank, p=self.p, form=self.form)
        self.learner = on_bank(self.template, bank, (), answers)
        rows = row_answers(bank, answers)
        self.answers += [PairAnswer(0, a.query_id, r) for a, r in zip(answers, rows)]
        self._next_id = max(self._next_id, int(first_id))

    def _check(self, bank: Bank) -> None:
        if bank.weights.shape != self.weights.shape or not np.array_equal(bank.weights,
                                                                          self.weights):
            raise ValueError('every context must plan the same weights (one shared Ω)')

    @property
    def active(self) -> int:
        return len(self.banks) - 1

    @property
    def bank(self) -> Bank:
        return self.banks[-1]

    def log_posterior(self) -> np.ndarray:
        """Return the log posterior over Ω from every answer on every pair (the learner's)."""
        return np.asarray(self.learner.log_posterior, dtype=float)

    def posterior(self) -> np.ndarray:
        return np.asarray(self.learner.posterior, dtype=float)

    def estimate(self) -> np.ndarray:
        return self.learner.estimate()

    def open_context(self, bank: Bank) -> Optional[Query]:
        """Make ``bank`` (a new pair's plans for the same weights) active; return its query."""
        self._check(bank)
        self.banks.append(bank)                  # every answer so far is on another pair now
        self.learner = on_bank(self.template, bank, [a.row for a in self.answers])
        return self._select()

    @property
    def open_regret(self) -> float:
        """Return the active pair's open regret (0 when nothing is left to ask)."""
        try:
            return float(self.learner.open_regret)
        except NoQueryError:
            return 0.0

    def _select(self) -> Optional[Query]:
        self.current, self.reason = None, ''
        if self.max_answers is not None and len(self.answers) >= self.max_answers:
            self.reason = f'iteration budget of {self.max_answers} reached (answers on every pair)'
            return None
        try:
            if self.stop_threshold > 0 and self.open_regret < self.stop_threshold:
                self.reason = (f'open regret {self.open_regret:.4g} below the stop threshold '
                               f'{self.stop_threshold:g} on pair {self.active}')
                return None
            s = self.learner.select()
        except NoQueryError as exc:
            self.reason = f'nothing to ask on pair {self.active}: {exc}'
            return None
        self.current = Query(id=self._next_id, i=s.i, j=s.j, value=s.value, fallback=s.fallback)
        return self.current

    def check(self, query_id: Optional[int], choice: int) -> Query:
        """Return the open query an answer applies to (``ValueError``: it does not apply)."""
        q = self.current
        if q is None:
            raise ValueError('no query is open on this start-goal pair'
                             + (f': {self.reason}' if self.reason else ''))
        if query_id is not None and query_id != q.id:
            raise ValueError(f'query {query_id} is not the current query ({q.id})')
        if choice not in (0, 1, 2):
            raise ValueError(f'choice must be 0 (A), 1 (B) or 2 (about the same), got {choice!r}')
        return q

    def submit(self, query_id: Optional[int], choice: int) -> Optional[Query]:
        """Apply an answer to the open query and return the next one (``ValueError``: nothing)."""
        q = self.check(query_id, choice)
        pending = self.learner.select()
        row = RowAnswer(*self.learner.query_features(pending), choice)
        self.learner.answer(pending.id, choice)
        self.answers.append(PairAnswer(self.active, q.id, row))
        self._next_id = q.id + 1
        return self._select()

    def check_undo(self, query_id: Optional[int] = None) -> PairAnswer:
        """Return the answer an undo takes back (``ValueError``: none on the active pair)."""
        if not self.answers or self.answers[-1].context != self.active:
            raise ValueError('nothing to undo on this start-goal pair')
        last = self.answers[-1]
        if query_id is not None and query_id != last.query_id:
            raise ValueError(f'undo names query {query_id}, the last answered is '
                             f'{last.query_id}')
        return last

    def undo(self, query_id: Optional[int] = None) -> Optional[Query]:
        """Drop the last answer given on the active pair and ask its query again."""
        last = self.check_undo(query_id)
        self.answers.pop()
        self.learner = self.learner.replayed(self.learner.history[:-1])
        self._next_id = last.query_id
        return self._select()
