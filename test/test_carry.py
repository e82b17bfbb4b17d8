"""Answers carried to another bank of the same Ω as feature rows (core.carry, issue 10)."""

from helpers import random_bank
import numpy as np
from pref_learning_ros.core.carry import CARRYING, check_carries, on_bank, row_answers
from pref_learning_ros.core.learning import Learner
from pref_learning_ros.core.lookahead import LookaheadLearner, VARIANTS
from pref_learning_ros.core.methods import BANK_METHODS, SAMPLE_METHODS
from pref_learning_ros.core.model import Path
from pref_learning_ros.core.queries import RowAnswer
import pytest


def _learner(method, bank):
    if method in VARIANTS:
        return LookaheadLearner(bank, VARIANTS[method])
    return Learner(bank, p=0.85, method=method, seed=4)


def _answer(learner, truth, n):
    for k in range(n):
        q = learner.select()
        fa, fb = learner.query_features(q)
        learner.answer(q.id, 2 if k == 1 else 0 if fa @ truth >= fb @ truth else 1)
    return learner


@pytest.mark.parametrize('method', CARRYING)
def test_carried_rows_count_like_the_answers_they_came_from(method):
    """Rows carried to the bank they were asked on give the replayed belief; replay keeps them."""
    bank = random_bank(np.random.default_rng(2))
    asked = _answer(_learner(method, bank), bank.weights[5], 4)
    rows = row_answers(bank, asked.history)
    carried = on_bank(asked, bank, rows)
    assert type(carried) is type(asked) and carried.history == []
    np.testing.assert_allclose(carried.log_posterior, asked.log_posterior, rtol=1e-12)
    np.testing.assert_allclose(carried.estimate(), asked.estimate(), rtol=1e-12)
    half = on_bank(asked, bank, rows[:2], asked.history[2:])
    np.testing.assert_allclose(half.log_posterior, asked.log_posterior, rtol=1e-12)
    again = half.replayed(half.history)
    assert again.carried == half.carried
    np.testing.assert_array_equal(again.log_posterior, half.log_posterior)


@pytest.mark.parametrize('method', ['lookahead', 'regret', 'deterministic'])
def test_rows_from_another_bank_move_the_belief(method):
    rng = np.random.default_rng(7)
    b0 = random_bank(rng)
    paths = [Path(np.zeros((1, 3)), f) for f in rng.normal(size=(b0.size, b0.dim))]
    other = random_bank(rng)
    b1 = type(b0).build(b0.weights, paths, b0.sense)          # same Ω, other paths
    rows = row_answers(other, _answer(_learner(method, other), other.weights[3], 3).history)
    fresh, carried = _learner(method, b1), on_bank(_learner(method, b0), b1, rows)
    assert carried.bank is b1 and len(carried.carried) == 3
    assert not np.allclose(carried.log_posterior, fresh.log_posterior)


def test_what_cannot_be_carried_is_refused():
    bank = random_bank(np.random.default_rng(1))
    for method in SAMPLE_METHODS:
        with pytest.raises(ValueError, match='MH samples'):
            check_carries(method)
    for method in CARRYING:
        check_carries(method)
    assert set(BANK_METHODS) <= set(CARRYING) and set(VARIANTS) <= set(CARRYING)
    with pytest.raises(TypeError, match='cannot carry'):
        on_bank(object(), bank, [])
    with pytest.raises(ValueError, match='features'):
        on_bank(_learner('regret', bank), bank, [RowAnswer(np.ones(2), np.zeros(2), 0)])
    with pytest.raises(ValueError, match='choice'):
        RowAnswer(np.ones(4), np.zeros(4), 3)
