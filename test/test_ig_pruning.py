"""
The pruned Entropy selection returns exactly what scoring the whole pool returns.

``best_information_gain`` skips the float32 scoring of pairs whose variance bound rules them
out of the ``refine`` best; the index and the value must equal the unpruned selection's (``==``)
on prior samples, on random posteriors, and on the posteriors real Driver and Extended Driver
Entropy runs visit.
"""

import pathlib

import numpy as np
from pref_learning_ros.cache import CACHE_ENV
from pref_learning_ros.core.information_gain import (_pruned_top, best_information_gain,
                                                     gain_bound, information_gain,
                                                     prune_margin, PRUNE_TOL, top_candidates)
from pref_learning_ros.core.mh import mh_samples
from pref_learning_ros.core.sample_learning import SampleLearner
from pref_learning_ros.core.users import make_choice_model, SimulatedUser
from pref_learning_ros.environments import scenario_from_dict
from pref_learning_ros.experiments.simulation import run_streams
import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent


def both(psi, samples, refine=256):
    """Return the pruned and the unpruned selection."""
    return (best_information_gain(psi, samples, refine),
            best_information_gain(psi, samples, refine, prune=False))


def rough(psi, samples):
    return information_gain(psi, samples, dtype=np.float32)


def packed_top(psi, samples, k):
    """``_pruned_top`` with every chunk that keeps a row packed, and pruning kept up."""
    return _pruned_top(psi, samples, k, whole=2.0, give_up=2.0)


@pytest.mark.parametrize('d', [1, 2, 4, 10, 19])
def test_pruned_equals_unpruned_on_prior_and_random_posteriors(d):
    rng = np.random.default_rng(d)
    psi = rng.normal(scale=3.0, size=(20_011, d))        # a ragged last chunk
    for answers in (0, 1, 3, 8, 20):
        samples = mh_samples(rng.normal(scale=3.0, size=(answers, d)), d, rng)
        new, old = both(psi, samples)
        assert new == old and type(new[0]) is int and type(new[1]) is float
        top, idx, _ = packed_top(psi, samples, 256)      # the packed path on its own
        assert np.array_equal(top, top_candidates(psi, samples, prune=False)[0])
        assert idx.size < psi.shape[0] or d > 4


def test_scored_pairs_get_bitwise_their_whole_pool_values_and_the_bound_holds():
    rng = np.random.default_rng(7)
    for d, scale in ((4, 3.0), (10, 3.0), (3, 40.0)):
        psi = rng.normal(scale=scale, size=(9_000 + d, d))
        samples = mh_samples(rng.normal(scale=3.0, size=(5, d)), d, rng)
        full = rough(psi, samples)
        for k in (1, 17, 256):
            for top, idx, val in (packed_top(psi, samples, k), _pruned_top(psi, samples, k)):
                assert np.array_equal(val.view(np.int64), full[idx].view(np.int64))
                assert np.array_equal(top, np.sort(np.argpartition(-full, k - 1)[:k]))
            assert packed_top(psi, samples, k)[1].size < psi.shape[0] or scale > 10
        # the kernel's float32 rounding stays far inside the margin
        assert np.all(full <= gain_bound(psi, samples) + prune_margin(samples.shape[0]) / 10)


def test_the_margin_covers_the_kernel_error_for_any_sample_count():
    assert prune_margin(100) == PRUNE_TOL
    assert prune_margin(100) > 10 * 7.4e-5
    assert PRUNE_TOL < prune_margin(20_000) < prune_margin(10 ** 6) < prune_margin(10 ** 8)


def test_a_tie_at_the_last_place_falls_back_to_the_whole_pool():
    rng = np.random.default_rng(3)
    psi = rng.normal(scale=3.0, size=(12_000, 4))
    samples = mh_samples(rng.normal(scale=3.0, size=(4, 4)), 4, rng)
    best = int(np.argmax(rough(psi, samples)))
    psi[np.arange(300) * 40] = psi[best]                 # 300 copies of the best pair
    full = rough(psi, samples)
    kth = np.sort(full)[-256]
    if np.count_nonzero(full >= kth) > 256:              # copies score bitwise alike here
        assert packed_top(psi, samples, 256)[0] is None
    new, old = both(psi, samples)
    assert new == old


def test_small_pools_refine_sizes_and_bad_rows():
    rng = np.random.default_rng(5)
    samples = mh_samples(rng.normal(size=(3, 4)), 4, rng)
    for n in (1, 2, 255, 256, 257, 3_000):
        psi = rng.normal(scale=3.0, size=(n, 4))
        for refine in (1, 2, 256, 10_000):
            new, old = both(psi, samples, refine)
            assert new == old
    psi = rng.normal(scale=3.0, size=(5_000, 4))
    psi[[3, 4000]] = np.nan                               # a NaN gain: the whole-pool path
    assert both(psi, samples)[0] == both(psi, samples)[1]
    assert top_candidates(psi, samples)[1] == psi.shape[0]
    psi[[3, 4000]] = 0.0                                  # identical paths: no gain
    assert both(psi, samples)[0] == both(psi, samples)[1]


@pytest.fixture(scope='module')
def driver_scenarios(tmp_path_factory):
    """Driver and Extended Driver with a 120,000-trajectory pool (60,000 Entropy pairs)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(CACHE_ENV, str(tmp_path_factory.mktemp('cache')))
        out = {}
        for name in ('driver', 'extended-driver'):
            data = yaml.safe_load((ROOT / 'config' / 'scenarios' / f'{name}.yaml').read_text())
            data['pool'] = {'size': 120_000, 'seed': 0}
            scen = scenario_from_dict(data)
            out[name] = (scen, scen.pair_pool(0))
        yield out


@pytest.mark.parametrize('name', ['driver', 'extended-driver'])
@pytest.mark.parametrize('run', [0, 1])
def test_pruned_equals_unpruned_along_real_entropy_runs(driver_scenarios, name, run):
    """The real learner and a simulated user, as ``simulation.run_once`` builds them."""
    scen, (pool_a, pool_b) = driver_scenarios[name]
    st = run_streams(0, run)
    w_u = scen.weight_space.sample(st.user, 1)[0]
    space = scen.weight_space
    learner = SampleLearner(pool_a, pool_b, scen.sense, method='entropy',
                            cone=space.cone if space.kind == 'cone' else None,
                            seed=st.selector_seed)
    user = SimulatedUser(w_u, scen.sense, make_choice_model('logistic', 1.0, scen.p), st.answers)
    psi = int(scen.sense) * (pool_a - pool_b)
    scored = []
    for _ in range(10):
        new, old = both(psi, learner.samples)
        assert new == old
        q = learner.select()
        assert (q.i, q.value) == old
        scored.append(top_candidates(psi, learner.samples)[1] / psi.shape[0])
        learner.answer(q.id, user.choose(*learner.query_features(q)))
    assert max(scored) < 0.5                             # most pairs were never scored
