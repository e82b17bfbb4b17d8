"""
A question and its answer: the objects every learner and the session share.

A ``Query`` names two bank entries shown as path A and path B; an ``Answer`` records which was
preferred (0: A, 1: B, 2: about the same). ``answer_for`` checks an answer against the open query.
A ``RowAnswer`` is an answer given on another bank, kept as the two paths' feature rows: it says
the same about the weights on every bank that plans them (``carry``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

__all__ = ['Answer', 'answer_for', 'NoQueryError', 'Query', 'RowAnswer']


class NoQueryError(RuntimeError):
    """Raised when Ω holds a single distinct path, so there is nothing to ask."""


@dataclass(frozen=True)
class Query:
    """One question: bank weights ``i`` and ``j``, shown as path A and path B."""

    id: int  # noqa: A003 - the query id, as shown to the operator
    i: int
    j: int
    value: float
    fallback: bool = False


@dataclass(frozen=True)
class Answer:
    """A recorded answer: which query, and A (0) or B (1) preferred, or 2: about the same."""

    query_id: int
    i: int
    j: int
    choice: int


@dataclass(frozen=True)
class RowAnswer:
    """An answer as feature rows: path A's ``a``, path B's ``b``, 0 (A), 1 (B) or 2 (the same)."""

    a: np.ndarray
    b: np.ndarray
    choice: int

    def __post_init__(self) -> None:
        a, b = np.asarray(self.a, dtype=float), np.asarray(self.b, dtype=float)
        if a.ndim != 1 or a.shape != b.shape:
            raise ValueError(f'an answer needs two feature rows of one length, got {a.shape} '
                             f'and {b.shape}')
        if self.choice not in (0, 1, 2):
            raise ValueError(f'choice must be 0 (A), 1 (B) or 2 (about the same), '
                             f'got {self.choice!r}')
        object.__setattr__(self, 'a', a)
        object.__setattr__(self, 'b', b)
        object.__setattr__(self, 'choice', int(self.choice))


def answer_for(pending: Optional[Query], query_id: int, choice: int) -> Answer:
    """Check an answer against the open query; raise ``ValueError`` if it does not apply."""
    if pending is None or query_id != pending.id:
        raise ValueError(f'query {query_id} is not the open query '
                         f"({'none' if pending is None else pending.id})")
    if choice not in (0, 1, 2):
        raise ValueError(f'choice must be 0 (A), 1 (B) or 2 (about the same), got {choice!r}')
    return Answer(query_id=pending.id, i=pending.i, j=pending.j, choice=int(choice))
