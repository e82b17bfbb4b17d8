"""Tests of the lapse likelihood (issue 23): posterior by hand, selectors against naive loops."""

import itertools
import math

import numpy as np
from pref_learning_ros.core.lookahead import (expected_posterior_regret, LookaheadLearner,
                                              LookaheadSettings, regret_matrix, VARIANTS)
from pref_learning_ros.core.lookahead_kernels import pruned_posterior_regret
from pref_learning_ros.core.lookahead_model import answer_loglik, noise_weights
from pref_learning_ros.core.stopping import promise, promise_text, stop_reason
from pref_learning_ros.core.users import PStepUser, SimulatedUser
import pytest
from test_lookahead import small_bank


def lapse_prob(delta, temp, nu, eps, o):
    """P(o) of the lapse model by hand: ε/2 + (1 − ε) Davidson (A, B), (1 − ε) Davidson (same)."""
    x = delta / temp
    den = math.exp(x / 2) + math.exp(-x / 2) + nu
    dav = [math.exp(x / 2) / den, math.exp(-x / 2) / den, nu / den][o]
    return (eps / 2 if o < 2 else 0.0) + (1 - eps) * dav


def naive_lapse_lookahead(bank, pi, temps, lapses, a, b, nu, regrets):
    """Σ_o min_c Σ_{j,t,e} π P(o | j, t, e) R(c, j), by loops."""
    total = 0.0
    for o in (0, 1, 2) if nu > 0 else (0, 1):
        best = math.inf
        for c in sorted(set(bank.path_of.tolist())):
            s = 0.0
            grid = itertools.product(range(bank.size), enumerate(temps), enumerate(lapses))
            for j, (t, temp), (e, eps) in grid:
                delta = bank.utilities[a, j] - bank.utilities[b, j]
                s += pi[j, t, e] * lapse_prob(delta, temp, nu, eps, o) * regrets[c, j]
            best = min(best, s)
        total += best
    return total


def _belief(bank, temps, lapses, seed=3):
    pi = np.random.default_rng(seed).random((bank.size, len(temps), len(lapses)))
    return pi / pi.sum()


def _allowed(bank):
    allowed = np.zeros(bank.n_paths, dtype=bool)
    allowed[bank.path_of] = True
    return allowed


def test_lapse_posterior_by_hand():
    """Two answers (A, then same): each particle's log posterior is the hand-computed sum."""
    bank = small_bank(n=12, seed=5)
    st = LookaheadSettings(temperatures=(0.5, 2.0), lapses=(0.0, 0.1, 0.4), nu=1.0)
    lr = LookaheadLearner(bank, st)
    q = lr.select()
    lr.answer(q.id, 0)
    q2 = lr.select()
    lr.answer(q2.id, 2)
    u = bank.utilities
    pa, pb = bank.path_of[q.i], bank.path_of[q.j]
    qa, qb = bank.path_of[q2.i], bank.path_of[q2.j]
    want = np.empty((bank.size, 2, 3))
    grid = itertools.product(range(bank.size), enumerate((0.5, 2.0)), enumerate((0.0, 0.1, 0.4)))
    for j, (t, temp), (e, eps) in grid:
        want[j, t, e] = (math.log(lapse_prob(u[pa, j] - u[pb, j], temp, 1.0, eps, 0))
                         + math.log(lapse_prob(u[qa, j] - u[qb, j], temp, 1.0, eps, 2)))
    want = np.exp(want - want.max())
    np.testing.assert_allclose(lr.particle_posterior, want / want.sum(), rtol=1e-10)
    np.testing.assert_allclose(lr.lapse_posterior, (want / want.sum()).sum(axis=(0, 1)))
    again = LookaheadLearner.replay(bank, lr.history, settings=st)
    np.testing.assert_array_equal(again.particle_posterior, lr.particle_posterior)


def test_a_slip_cannot_bury_a_weight():
    """Under lapse ε an answer's likelihood ratio is at most (1 − ε/2) / (ε/2), however easy."""
    ll = answer_loglik(np.array([[-500.0], [500.0]]), np.ones((2, 1)), 0, 'logistic',
                       np.ones((1, 1)), 0.0, 0.85, 0.0, np.array([0.0, 0.2]))
    assert ll.shape == (2, 1, 2)
    assert ll[0, 0, 0] < -400                                  # no lapse: all but impossible
    assert ll[0, 0, 1] - ll[1, 0, 1] == pytest.approx(math.log(0.1 / 0.9))


@pytest.mark.parametrize('nu', [0.0, 1.0])
def test_lapse_selectors_match_the_naive_loop(nu):
    """Exact and pruned kernels, fed ``noise_weights``, give the loops' scores."""
    bank = small_bank()
    temps, lapses = np.array([0.5, 1.0, 2.0]), np.array([0.0, 0.05, 0.3])
    pi = _belief(bank, temps, lapses)
    regrets = regret_matrix(bank, 'difference')
    allowed = _allowed(bank)
    pairs = np.array(list(itertools.combinations(range(bank.n_paths), 2)))
    want = np.array([naive_lapse_lookahead(bank, pi, temps, lapses, a, b, nu, regrets)
                     for a, b in pairs])
    w, c = noise_weights(pi, lapses)
    exact = expected_posterior_regret(bank.utilities, regrets, w, temps, pairs, allowed,
                                      'logistic', nu, 0.85, 0.0, block=3, dtype=np.float64,
                                      offset=c)
    np.testing.assert_allclose(exact, want, rtol=1e-10, atol=1e-12)
    pruned = pruned_posterior_regret(bank.utilities, regrets, w, temps, pairs, allowed, nu,
                                     block=4, offset=c)
    np.testing.assert_allclose(pruned, want, rtol=1e-4, atol=1e-6)
    assert int(np.argmin(pruned)) == int(np.argmin(want))


def test_learner_asks_the_naive_loops_best_pair():
    """The default's query is the loops' argmin over the candidate pairs (here: every pair)."""
    bank = small_bank(n=30, seed=9)
    st = VARIANTS['lookahead']
    lr = LookaheadLearner(bank, st)
    user = SimulatedUser(bank.weights[4], bank.sense, PStepUser(0.8), np.random.default_rng(2))
    for _ in range(3):
        q = lr.select()
        lr.answer(q.id, user.choose(*lr.query_features(q)))
    q = lr.select()
    pi = lr.particle_posterior
    regrets = regret_matrix(bank, 'difference')
    askable = sorted(set(bank.path_of.tolist()))
    scores = {(a, b): naive_lapse_lookahead(bank, pi, st.temperatures, st.lapses, a, b, st.nu,
                                            regrets)
              for a, b in itertools.combinations(askable, 2)}
    best = min(scores, key=scores.get)
    asked = tuple(sorted((bank.path_of[q.i], bank.path_of[q.j])))
    assert scores[asked] == pytest.approx(scores[best], rel=1e-4)


def test_no_lapse_grid_is_the_issue_12_learner():
    """``lapses=(0.0,)`` (every study variant) leaves the posterior and queries bit for bit."""
    bank = small_bank(n=30, seed=9)
    with_grid = LookaheadLearner(bank, LookaheadSettings(lapses=(0.0,)))
    assert with_grid.particle_posterior.shape == (bank.size, 7, 1)
    for c in (0, 1, 2, 0):
        q = with_grid.select()
        with_grid.answer(q.id, c)
    w, c = noise_weights(with_grid.particle_posterior, np.zeros(1))
    np.testing.assert_array_equal(w, with_grid.joint_posterior)
    assert not c.any()


@pytest.mark.parametrize('bad', [{'lapses': ()}, {'lapses': (1.0,)}, {'lapses': (-0.1,)},
                                 {'likelihood': 'pmodel', 'lapses': (0.0, 0.1)},
                                 {'lapses': (0.0, 0.1), 'lapse_prior': (1.0,)},
                                 {'lapses': (0.0, 0.1), 'lapse_prior': (1.0, 0.0)}])
def test_bad_lapse_settings_are_refused(bad):
    with pytest.raises(ValueError, match='lapse'):
        LookaheadSettings(**bad)


def test_stop_and_its_promise():
    """The lookahead stops on the posterior chance; the paper's learner on its open regret."""
    bank = small_bank(n=30, seed=9)
    lr = LookaheadLearner(bank, VARIANTS['lookahead'])
    tau = 0.05
    chance = lr.exceed_probability(tau)
    cell = lr._excess[lr.estimate_path()]
    assert chance == pytest.approx(float(lr.posterior[cell > tau].sum()))
    assert (stop_reason(lr, tau) is None) == (chance >= 0.1)
    assert stop_reason(lr, 1e9) is not None                    # no error can exceed that
    text = promise_text(0.05)
    assert text == 'at most 1 in 10 chance the path is more than 5 % worse than your best'
    assert promise(lr, 0.05) == text and promise(lr, 0.0) is None

    class Paper:
        open_regret = 0.3
    assert promise(Paper(), 0.05) is None
    assert 'below the stop threshold' in stop_reason(Paper(), 0.5)
    assert stop_reason(Paper(), 0.1) is None


@pytest.mark.parametrize('prior', [None, (0.5, 0.3, 0.2)])
def test_the_stop_reads_a_tempered_posterior_by_hand(prior):
    """P(error > τ) of the stop: prior × likelihood^γ over the particles, then the weights."""
    bank = small_bank(n=30, seed=9)
    st = LookaheadSettings(**{**VARIANTS['lookahead'].__dict__, 'lapse_prior': prior})
    lr = LookaheadLearner(bank, st)
    user = SimulatedUser(bank.weights[4], bank.sense, PStepUser(0.9), np.random.default_rng(5))
    for _ in range(4):
        q = lr.select()
        lr.answer(q.id, user.choose(*lr.query_features(q)))
    prior = 0.0 if st.lapse_prior is None else np.log(np.array(st.lapse_prior))
    loglik = np.zeros((bank.size, len(st.temperatures), len(st.lapses)))
    u = bank.utilities
    for a in lr.history:
        pa, pb = bank.path_of[a.i], bank.path_of[a.j]
        for j, (t, temp), (e, eps) in itertools.product(
                range(bank.size), enumerate(st.temperatures), enumerate(st.lapses)):
            loglik[j, t, e] += math.log(lapse_prob(u[pa, j] - u[pb, j], temp, st.nu, eps,
                                                   a.choice))
    tempered = np.exp(prior + st.stop_temper * loglik - (prior + st.stop_temper * loglik).max())
    pi_w = tempered.sum(axis=(1, 2)) / tempered.sum()
    row = lr._excess[lr.estimate_path()]
    for tau in (0.1, 0.05, 0.02):
        assert lr.exceed_probability(tau) == pytest.approx(float(pi_w[row > tau].sum()),
                                                           abs=1e-12)
    assert 0.0 < st.stop_temper < 1.0
    with pytest.raises(ValueError, match='stop_temper'):
        LookaheadSettings(stop_temper=0.0)
