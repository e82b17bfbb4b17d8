"""Tests of the issue-12 learners: lookahead, Bayes path, equal answers, replay."""

import itertools
import math

import numpy as np
from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.learning import Answer, answer_for, Learner, log_posterior, Query
from pref_learning_ros.core.lookahead import (bayes_path, candidate_pairs, davidson_probs,
                                              expected_posterior_regret, LookaheadLearner,
                                              LookaheadSettings, max_regret_pair,
                                              regret_matrix, VARIANTS)
from pref_learning_ros.core.lookahead_kernels import (outcome_probabilities, PairCache,
                                                      pruned_posterior_regret)
from pref_learning_ros.core.methods import (ALL_METHODS, DEFAULT_METHOD, LOOKAHEAD_METHODS,
                                            STUDY_METHODS)
from pref_learning_ros.core.model import Path, Sense
from pref_learning_ros.core.sample_learning import log_likelihood
from pref_learning_ros.core.users import LogisticUser, SimulatedUser
import pytest


def small_bank(n=24, d=3, seed=1, sense=Sense.COST):
    rng = np.random.default_rng(seed)
    w = np.abs(rng.standard_normal((n, d))) + 0.05
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    cand = np.abs(rng.standard_normal((8, d))) * 3 + 1
    util = int(sense) * cand @ w.T
    paths = [Path(np.zeros((1, 3)), cand[int(np.argmax(util[:, j]))]) for j in range(n)]
    return Bank.build(w, paths, sense)


def naive_lookahead(bank, pi, temps, a, b, nu, regrets):
    """Loop over outcomes, particles and paths: Σ_o min_c Σ_jt π P(o|jt) R(c, j)."""
    total = 0.0
    allowed = set(bank.path_of.tolist())
    for o in (0, 1, 2) if nu > 0 else (0, 1):
        best = math.inf
        for c in allowed:
            s = 0.0
            for j in range(bank.size):
                for t, temp in enumerate(temps):
                    delta = bank.utilities[a, j] - bank.utilities[b, j]
                    x = delta / temp
                    den = math.exp(x / 2) + math.exp(-x / 2) + nu
                    prob = [math.exp(x / 2) / den, math.exp(-x / 2) / den, nu / den][o]
                    s += pi[j, t] * prob * regrets[c, j]
            best = min(best, s)
        total += best
    return total


@pytest.mark.parametrize('regret', ['difference', 'ratio'])
@pytest.mark.parametrize('nu', [0.0, 1.0])
def test_lookahead_matches_naive_loop(regret, nu):
    bank = small_bank()
    rng = np.random.default_rng(3)
    temps = np.array([0.5, 1.0, 2.0])
    pi = rng.random((bank.size, 3))
    pi /= pi.sum()
    regrets = regret_matrix(bank, regret)
    allowed = np.zeros(bank.n_paths, dtype=bool)
    allowed[bank.path_of] = True
    pairs = np.array(list(itertools.combinations(range(bank.n_paths), 2)))
    got = expected_posterior_regret(bank.utilities, regrets, pi, temps, pairs, allowed,
                                    'logistic', nu, 0.85, 0.0, block=2, dtype=np.float64)
    want = [naive_lookahead(bank, pi, temps, a, b, nu, regrets) for a, b in pairs]
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)
    fast = expected_posterior_regret(bank.utilities, regrets, pi, temps, pairs, allowed,
                                     'logistic', nu, 0.85, 0.0)
    np.testing.assert_allclose(fast, want, rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize('nu', [0.0, 1.0])
def test_pair_cache_is_bitwise_the_direct_computation(nu):
    """Cached pair probabilities and query scores equal the uncached ones exactly."""
    bank = small_bank()
    temps = np.array([0.1, 0.5, 2.0])
    pairs = np.array(list(itertools.combinations(range(bank.n_paths), 2)))
    # a budget of 3 pairs: most rows are dropped and computed again
    cache = PairCache(bank.utilities, temps, nu, budget_bytes=3 * 3 * bank.size * 3 * 4, blocks=1)
    regrets = regret_matrix(bank, 'difference')
    allowed = np.zeros(bank.n_paths, dtype=bool)
    allowed[bank.path_of] = True
    rng = np.random.default_rng(8)
    for k in range(6):
        sub = pairs[rng.permutation(len(pairs))[:2 + k]] if k < 5 else pairs
        want = outcome_probabilities(bank.utilities[sub[:, 0]] - bank.utilities[sub[:, 1]],
                                     temps, nu)
        for _ in range(2):                             # the second time from the block memo
            got = cache.block(sub[:, 0], sub[:, 1])
            assert len(got) == len(want)
            for g, w in zip(got, want):
                np.testing.assert_array_equal(g, w)
                assert g.dtype == w.dtype and g.flags.c_contiguous
        pi = rng.random((bank.size, 3))
        pi /= pi.sum()
        args = (bank.utilities, regrets, pi, temps, sub, allowed, 'logistic', nu, 0.85, 0.0)
        np.testing.assert_array_equal(expected_posterior_regret(*args, block=4, cache=cache),
                                      expected_posterior_regret(*args, block=4))
    assert len(cache._pairs) <= len(pairs) and len(cache._blocks) == 1


def test_pmodel_lookahead_matches_naive_loop():
    bank = small_bank()
    pi = np.random.default_rng(6).random((bank.size, 1))
    pi /= pi.sum()
    r = regret_matrix(bank, 'difference')
    allowed = np.zeros(bank.n_paths, dtype=bool)
    allowed[bank.path_of] = True
    pairs = np.array(list(itertools.combinations(range(bank.n_paths), 2)))
    got = expected_posterior_regret(bank.utilities, r, pi, np.ones(1), pairs, allowed,
                                    'pmodel', 0.0, 0.8, 0.0)
    for (a, b), g in zip(pairs, got):
        d = bank.utilities[a] - bank.utilities[b]
        want = 0.0
        for agree in (d >= 0, d <= 0):
            lik = np.where(agree, 0.8, 0.2) * pi[:, 0]
            want += min(float(r[c] @ lik) for c in np.flatnonzero(allowed))
        assert g == pytest.approx(want)


def test_bayes_path_matches_naive_loop():
    bank = small_bank()
    pi = np.random.default_rng(4).random(bank.size)
    pi /= pi.sum()
    r = regret_matrix(bank, 'difference')
    allowed = np.zeros(bank.n_paths, dtype=bool)
    allowed[bank.path_of] = True
    risks = {c: sum(pi[j] * (bank.u_star[j] - bank.utilities[c, j]) for j in range(bank.size))
             for c in np.flatnonzero(allowed)}
    c, risk = bayes_path(r, pi, allowed)
    assert c == min(risks, key=risks.get)
    assert risk == pytest.approx(risks[c])


def test_max_regret_pair_matches_naive_loop():
    bank = small_bank()
    pi = np.random.default_rng(5).random(bank.size)
    r = regret_matrix(bank, 'difference')
    po = bank.path_of
    best, arg = -1.0, None
    for i in range(bank.size):
        for j in range(i + 1, bank.size):
            if po[i] != po[j]:
                v = pi[i] * pi[j] / pi.max() ** 2 * (r[po[i], j] + r[po[j], i])
                if v > best:
                    best, arg = v, (i, j)
    i, j, v = max_regret_pair(r, pi, po)
    assert (i, j) == arg and v == pytest.approx(best)


def test_davidson_hand_computation():
    # Δ = 1, T = 1, ν = 1: P(same) = 1 / (e^½ + e^-½ + 1), P(A) = e^½ / (…)
    den = math.exp(0.5) + math.exp(-0.5) + 1.0
    pa, pb, ps = davidson_probs(np.array(1.0), np.array(1.0), 1.0)
    assert (pa, pb, ps) == pytest.approx((math.exp(0.5) / den, math.exp(-0.5) / den, 1 / den))
    pa0, pb0, ps0 = davidson_probs(np.array(1.0), np.array(2.0), 0.0)
    assert pa0 == pytest.approx(1 / (1 + math.exp(-0.5))) and ps0 == 0.0
    big = davidson_probs(np.array([-800.0, 800.0]), np.array(1.0), 1.0)
    assert np.all(np.isfinite(big)) and np.allclose(big.sum(axis=0), 1.0)


def test_mh_likelihood_of_same_answer_by_hand():
    w = np.array([[0.3, -0.2]])
    psi = np.array([[1.0, 2.0]])
    z = 0.3 - 0.4
    want = math.log(1.0 / (2 * math.cosh(z / 2) + 1.0))
    assert log_likelihood(w, np.empty((0, 2)), psi)[0] == pytest.approx(want)


def test_pmodel_same_answer_by_hand():
    w = np.array([[1.0, 0.0], [0.0, 1.0], [0.7, 0.7]])
    fa, fb = np.array([[10.0, 1.0]]), np.array([[10.2, 5.0]])
    # costs: u = -φ·w; w0: 10 vs 10.2 (|Δ| 0.2 ≤ 0.05·10.2) agrees; w1: 1 vs 5 does not;
    # w2: 7.7 vs 10.64 does not
    lp = log_posterior(w, np.empty((0, 2)), np.empty((0, 2)), Sense.COST, 0.8, same=(fa, fb))
    np.testing.assert_allclose(lp, [math.log(0.8), math.log(0.2), math.log(0.2)])


def test_bank_learner_takes_same_answer_and_replays():
    bank = small_bank()
    lr = Learner(bank, p=0.85)
    q = lr.select()
    lr.answer(q.id, 2)
    again = Learner.replay(bank, lr.history, p=0.85)
    np.testing.assert_array_equal(again.log_posterior, lr.log_posterior)
    assert again.select() == lr.select()


def test_answer_choice_checked():
    q = Query(id=1, i=0, j=1, value=0.0)
    assert answer_for(q, 1, 2).choice == 2
    with pytest.raises(ValueError, match='choice'):
        answer_for(q, 1, 3)


@pytest.mark.parametrize('method', LOOKAHEAD_METHODS)
def test_every_variant_replays_to_the_same_state(method):
    bank = small_bank(n=40, seed=7)
    user = SimulatedUser(bank.weights[3], bank.sense, LogisticUser(1.0),
                         np.random.default_rng(0), indifference=0.3)
    lr = LookaheadLearner(bank, VARIANTS[method])
    for _ in range(5):
        q = lr.select()
        lr.answer(q.id, user.choose(*lr.query_features(q)))
    again = LookaheadLearner.replay(bank, lr.history, settings=VARIANTS[method])
    np.testing.assert_array_equal(again.joint_posterior, lr.joint_posterior)
    assert again.select() == lr.select()
    assert again.estimate_path() == lr.estimate_path()
    assert bank.path_of[np.flatnonzero((bank.weights == lr.estimate()).all(axis=1))[0]] == \
        lr.estimate_path()


def test_bad_answer_changes_nothing():
    bank = small_bank()
    lr = LookaheadLearner(bank)
    q = lr.select()
    before = lr.joint_posterior
    for bad in ((q.id + 1, 0), (q.id, 5)):
        with pytest.raises(ValueError):
            lr.answer(*bad)
    np.testing.assert_array_equal(lr.joint_posterior, before)
    assert lr.history == [] and lr.select() is q
    with pytest.raises(ValueError):
        lr._apply(Answer(query_id=1, i=0, j=bank.size, choice=0))


def test_temperature_is_learned():
    bank = small_bank(n=60, seed=2)
    lr = LookaheadLearner(bank, LookaheadSettings(temperatures=(0.1, 10.0)))
    truth = bank.weights[5]
    for _ in range(6):            # a noiseless user: the small temperature should win
        q = lr.select()
        fa, fb = lr.query_features(q)
        lr.answer(q.id, 0 if -fa @ truth >= -fb @ truth else 1)
    t = lr.temperature_posterior
    assert t[0] > t[1]


@pytest.mark.parametrize('bad', [{'likelihood': 'probit'}, {'regret': 'square'},
                                 {'acquisition': 'greedy'}, {'temperatures': ()},
                                 {'temperatures': (0.0,)}, {'nu': -1.0}, {'p': 0.4},
                                 {'top_paths': 1}, {'top_paths': -3}])
def test_bad_settings_are_refused(bad):
    with pytest.raises(ValueError):
        LookaheadSettings(**bad)


def test_user_indifference():
    w = np.array([1.0, 0.0])
    draws = np.random.default_rng(9).random(3)
    user = SimulatedUser(w, Sense.REWARD, LogisticUser(1.0), np.random.default_rng(9), 0.5)
    assert user.choose(np.array([1.0, 0.0]), np.array([1.2, 3.0])) == 2
    assert user.choose(np.array([3.0, 0.0]), np.array([1.0, 0.0])) == int(draws[1] >= 0.8808)
    plain = SimulatedUser(w, Sense.REWARD, LogisticUser(1.0), np.random.default_rng(9))
    assert plain.choose(np.array([1.0, 0.0]), np.array([1.2, 3.0])) == int(draws[0] >= 0.4502)
    for bad in (-0.1, float('nan')):
        with pytest.raises(ValueError, match='indifference'):
            SimulatedUser(w, Sense.REWARD, LogisticUser(1.0), np.random.default_rng(0), bad)


def test_methods_registered():
    """The public face: the paper's methods and the project's learner; variants are the study's."""
    assert ALL_METHODS == ('regret', 'deterministic', 'random', 'entropy', 'volume',
                           'sample-regret', 'lookahead')
    assert DEFAULT_METHOD == 'lookahead' and LOOKAHEAD_METHODS == (DEFAULT_METHOD,) + STUDY_METHODS
    assert not set(STUDY_METHODS) & set(ALL_METHODS) and len(STUDY_METHODS) == 12
    st = VARIANTS[DEFAULT_METHOD]
    assert st.lapses == (0.0, 0.05, 0.15) and st.lapse_prior is None and st.stop_temper == 0.35


def test_candidate_pairs_never_offer_a_path_without_a_weight():
    """More candidates asked for than askable paths: the unaskable ones stay out."""
    mass = np.array([0.3, -1.0, 0.5, 0.2, -1.0])
    pairs = candidate_pairs(mass, 10)
    assert pairs.tolist() == [[0, 2], [0, 3], [2, 3]]
    assert candidate_pairs(mass, 2).tolist() == [[0, 2]]         # the two most plausible
    assert candidate_pairs(mass, 0).tolist() == pairs.tolist()   # 0: every askable path


@pytest.mark.parametrize('nu', [0.0, 1.0])
def test_pruned_kernel_matches_the_naive_loop(nu):
    """float32 products, pruned weights, complement outcome: close to the exact loop."""
    bank = small_bank()
    rng = np.random.default_rng(4)
    temps = np.array([0.5, 1.0, 2.0])
    pi = rng.random((bank.size, 3))
    pi[:5] *= 1e-14                                  # five weights all but ruled out
    pi /= pi.sum()
    regrets = regret_matrix(bank, 'difference')
    allowed = np.zeros(bank.n_paths, dtype=bool)
    allowed[bank.path_of] = True
    pairs = np.array(list(itertools.combinations(range(bank.n_paths), 2)))
    want = np.array([naive_lookahead(bank, pi, temps, a, b, nu, regrets) for a, b in pairs])
    got = pruned_posterior_regret(bank.utilities, regrets, pi, temps, pairs, allowed, nu,
                                  block=3)
    np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-6)
    assert int(np.argmin(got)) == int(np.argmin(want))


def test_wide_variant_asks_beyond_the_30_most_plausible_paths():
    st = VARIANTS['lookahead-wide']
    assert st.top_paths == 100 and st.kernel == 'pruned'
    with pytest.raises(ValueError, match='kernel'):
        LookaheadSettings(likelihood='pmodel', kernel='pruned')
    with pytest.raises(ValueError, match='kernel'):
        LookaheadSettings(kernel='quick')
