"""
Answers carried from one bank to another as feature rows: one belief across query contexts.

Banks built for the same sampled weights Ω (say, one per start-goal pair of a map) share one
belief: an answer on one bank says which of two feature rows the user prefers (or that they are
about the same), and that statement about the weights holds on every bank. ``on_bank`` builds a
learner of the same kind and settings as a given one on another bank, seeded with such foreign
answers (``queries.RowAnswer``) and then replaying its own bank's answers, so its state still
follows from the banks and the answers: an undo is a replay of all but the last answer.

The Ω learners carry answers (``CARRYING``: the bank methods of ``learning.Learner`` and every
``lookahead.VARIANTS`` learner). The MH ``SampleLearner`` does not: its query pool (or path set)
belongs to one bank, and it resamples a chain for every answer replayed.
"""

from __future__ import annotations

from typing import Any, Sequence

from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.learning import Learner
from pref_learning_ros.core.lookahead import LookaheadLearner
from pref_learning_ros.core.methods import BANK_METHODS, LOOKAHEAD_METHODS
from pref_learning_ros.core.queries import Answer, RowAnswer

__all__ = ['CARRYING', 'check_carries', 'on_bank', 'row_answers']

CARRYING = BANK_METHODS + LOOKAHEAD_METHODS     # the methods whose learners ``on_bank`` takes


def check_carries(method: str) -> None:
    """Raise ``ValueError`` (one line) unless ``method``'s learner can carry answers."""
    if method not in CARRYING:
        raise ValueError(f'method {method!r} learns from MH samples and cannot carry answers '
                         'from one start-goal pair to the next; use a bank or lookahead method '
                         f"({', '.join(CARRYING)})")


def row_answers(bank: Bank, answers: Sequence[Answer]) -> list[RowAnswer]:
    """Return bank answers (weight indices ``i``, ``j``) as their paths' feature rows."""
    feats, po = bank.features, bank.path_of
    return [RowAnswer(feats[po[a.i]], feats[po[a.j]], a.choice) for a in answers]


def on_bank(learner: Any, bank: Bank, carried: Sequence[RowAnswer] = (),
            history: Sequence[Answer] = ()) -> Any:
    """
    Return a fresh learner of ``learner``'s kind and settings on ``bank``.

    It has taken the foreign answers ``carried`` (feature rows, in order) and then replayed
    ``history`` (answers on ``bank``); ``learner``'s own bank and answers play no part. Raises
    ``TypeError`` for a learner that cannot carry answers (an MH ``SampleLearner``) and
    ``ValueError`` for rows of another length than the bank's features.
    """
    carried = tuple(carried)
    for r in carried:
        if r.a.shape != (bank.dim,):
            raise ValueError(f'a carried answer has {r.a.size} features, the bank {bank.dim}')
    if isinstance(learner, LookaheadLearner):
        return LookaheadLearner(bank, learner.settings, list(history), carried)
    if isinstance(learner, Learner):
        return Learner(bank, p=learner.p, form=learner.form, method=learner.method,
                       seed=learner.seed, history=list(history), carried=carried)
    raise TypeError(f'a {type(learner).__name__} cannot carry answers to another bank')
