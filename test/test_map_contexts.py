"""Query contexts across start-goal pairs: answers on one pair inform the queries on the next."""

from dataclasses import astuple

import numpy as np
from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.learning import (Learner, log_posterior, pair_regret,
                                             select_max_regret)
from pref_learning_ros.core.lookahead import answer_loglik, LookaheadLearner, VARIANTS
from pref_learning_ros.environments.map.contexts import PairContexts
from pref_learning_ros.environments.map.scenario import PoseGoal
import pytest


@pytest.fixture(scope='module')
def two_pairs():
    from pref_learning_ros.environments import load_scenario
    scen = load_scenario('facility')
    w = scen.weight_space.sample(np.random.default_rng(3), 40)
    banks = []
    for sg in (scen.start_goal_pairs[0], PoseGoal((1.5, 8.5, 0.0), (16.0, 1.0))):
        planner = scen.planner_for(sg.start, sg.goal)
        banks.append(Bank.build(w, planner.optimal_paths(w), planner.sense))
    return scen, w, banks


def test_answers_on_one_pair_carry_over_to_the_next(two_pairs):
    scen, w, (b0, b1) = two_pairs
    truth = w[7]
    learner = Learner(b0, p=0.85, seed=0)
    for _ in range(3):
        q = learner.select()
        fa, fb = learner.query_features(q)
        learner.answer(q.id, 0 if fa @ truth <= fb @ truth else 1)
    ctx = PairContexts(w, 0.85)
    ctx.seed(b0, learner.history, learner.iteration + 1)
    np.testing.assert_allclose(ctx.log_posterior(), learner.log_posterior)
    q = ctx.open_context(b1)
    assert q.id == 4 and ctx.active == 1
    fresh = PairContexts(w, 0.85)
    fresh.seed(b1, [], 1)
    assert not np.allclose(ctx.log_posterior(), fresh.log_posterior())
    fa, fb = b1.features[b1.path_of[q.i]], b1.features[b1.path_of[q.j]]
    ctx.submit(q.id, 1)
    rows = [(b0.features[b0.path_of[a.i]], b0.features[b0.path_of[a.j]])[::1 - 2 * a.choice]
            for a in learner.history]
    pref = np.vstack([r[0] for r in rows] + [fb])
    other = np.vstack([r[1] for r in rows] + [fa])
    np.testing.assert_allclose(ctx.log_posterior(), log_posterior(w, pref, other, b1.sense, 0.85))
    ctx.undo()
    assert ctx.current.id == 4 and len(ctx.answers) == 3


def test_bad_answers_and_foreign_banks_change_nothing(two_pairs):
    scen, w, (b0, b1) = two_pairs
    ctx = PairContexts(w, 0.85)
    ctx.seed(b0, [], 1)
    q = ctx.open_context(b1)
    for qid, choice, msg in ((q.id + 1, 0, 'not the current'), (q.id, 3, 'choice must be')):
        with pytest.raises(ValueError, match=msg):
            ctx.submit(qid, choice)
    assert ctx.answers == [] and ctx.current == q
    with pytest.raises(ValueError, match='nothing to undo'):
        ctx.undo()
    other = Bank.build(w[:10], b1.paths[:1] * 10, b1.sense)
    with pytest.raises(ValueError, match='same weights'):
        ctx.open_context(other)


def _answered(learner, truth, n, same_at=None):
    """Answer ``n`` queries as the truth says (about the same at query ``same_at``)."""
    for k in range(n):
        q = learner.select()
        fa, fb = learner.query_features(q)
        learner.answer(q.id, 2 if k == same_at else 0 if fa @ truth <= fb @ truth else 1)
    return learner


def _rows(bank, answers):
    po, f = bank.path_of, bank.features
    return [(f[po[a.i]], f[po[a.j]], a.choice) for a in answers]


def _naive_lookahead(bank, settings, rows):
    """Return a lookahead posterior and estimate over Ω × T × lapses from feature rows."""
    temps = np.array([1.0] if settings.likelihood == 'pmodel' else settings.temperatures)
    lapses = np.array(settings.lapses)
    w, s = bank.weights, int(bank.sense)
    log_post = np.zeros((bank.size, len(temps), len(lapses)))
    if settings.lapse_prior is not None:
        log_post += np.log(settings.lapse_prior)
    for fa, fb, choice in rows:
        ua, ub = s * (w @ fa), s * (w @ fb)
        log_post += answer_loglik((ua - ub)[:, None], np.maximum(abs(ua), abs(ub))[:, None],
                                  choice, settings.likelihood, temps[None, :], settings.nu,
                                  settings.p, settings.rel, lapses)
    pi = np.exp(log_post - log_post.max())
    pi = (pi / pi.sum()).sum(axis=(1, 2))
    u = s * (bank.features @ w.T)                                    # (P, N)
    regrets = u[bank.path_of, np.arange(bank.size)][None, :] - u
    risk = np.array([regrets[c] @ pi if np.any(bank.path_of == c) else np.inf
                     for c in range(bank.n_paths)])
    cell = bank.path_of == int(np.argmin(risk))
    return pi, w[int(np.argmax(np.where(cell, pi, -1.0)))]


def test_contexts_follow_a_lookahead_learner(two_pairs):
    scen, w, (b0, b1) = two_pairs
    first = _answered(LookaheadLearner(b0, VARIANTS['lookahead']), w[7], 3, same_at=1)
    ctx = PairContexts(w, learner=first)
    ctx.seed(b0, first.history, first.iteration + 1)
    np.testing.assert_allclose(ctx.posterior(), first.posterior)
    q = ctx.open_context(b1)
    assert q.id == 4 and ctx.active == 1
    fa, fb = b1.features[b1.path_of[q.i]], b1.features[b1.path_of[q.j]]
    ctx.submit(q.id, 1)
    q2 = ctx.current
    ctx.submit(q2.id, 2)                      # "about the same" is taken on a robot pair too
    assert [a.choice for a in ctx.answers] == [a.choice for a in first.history] + [1, 2]
    ga, gb = b1.features[b1.path_of[q2.i]], b1.features[b1.path_of[q2.j]]
    rows = _rows(b0, first.history) + [(fa, fb, 1), (ga, gb, 2)]
    pi, est = _naive_lookahead(b1, VARIANTS['lookahead'], rows)
    np.testing.assert_allclose(ctx.posterior(), pi, rtol=1e-9, atol=1e-15)
    np.testing.assert_array_equal(ctx.estimate(), est)
    pmodel = PairContexts(w, 0.85)                   # what the contexts did before issue 10
    pmodel.seed(b0, first.history, first.iteration + 1)
    pmodel.open_context(b1)
    pmodel.submit(q.id, 1)
    assert not np.allclose(pmodel.posterior(), ctx.posterior(), atol=1e-3)


@pytest.mark.parametrize('method', ['lookahead', 'bayes-regret', 'regret', 'random'])
def test_undo_on_a_new_pair_restores_the_state(two_pairs, method):
    scen, w, (b0, b1) = two_pairs
    first = (LookaheadLearner(b0, VARIANTS[method]) if method in VARIANTS
             else Learner(b0, p=0.85, method=method, seed=5))
    _answered(first, w[11], 2)
    ctx = PairContexts(w, learner=first)
    ctx.seed(b0, first.history, first.iteration + 1)
    ctx.open_context(b1)
    with pytest.raises(ValueError, match='nothing to undo'):      # the answers are on pair 0
        ctx.undo()
    ctx.submit(None, 0)
    before = (ctx.current, ctx.log_posterior(), ctx.estimate(), list(ctx.answers))
    ctx.submit(None, 1)
    with pytest.raises(ValueError, match='the last answered is'):
        ctx.undo(before[0].id + 1)
    again = ctx.undo(before[0].id)
    assert again is ctx.current and ctx.answers == before[3]
    np.testing.assert_array_equal(astuple(again), astuple(before[0]))     # NaN value: random
    np.testing.assert_array_equal(ctx.log_posterior(), before[1])
    np.testing.assert_array_equal(ctx.estimate(), before[2])


def test_bank_learner_contexts_ask_what_they_asked_before(two_pairs):
    """Regression: the p-model contexts still select by eq. 13 on every pair's rows."""
    scen, w, (b0, b1) = two_pairs
    first = _answered(Learner(b0, p=0.85, seed=0), w[3], 3)
    for ctx in (PairContexts(w, 0.85), PairContexts(w, learner=first)):
        ctx.seed(b0, first.history, first.iteration + 1)
        q = ctx.open_context(b1)
        for choice in (0, 1):
            rows = [a.row for a in ctx.answers]
            pref = np.array([r.a if r.choice == 0 else r.b for r in rows])
            other = np.array([r.b if r.choice == 0 else r.a for r in rows])
            log_post = log_posterior(w, pref, other, b1.sense, 0.85)
            np.testing.assert_array_equal(ctx.log_posterior(), log_post)
            s = select_max_regret(b1, log_post, 'excess', symmetric=pair_regret(b1))
            assert (q.i, q.j, q.value) == (s.i, s.j, s.value)
            q = ctx.submit(q.id, choice)
