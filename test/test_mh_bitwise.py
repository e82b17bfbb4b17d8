"""
Both MH walks give the step-by-step sampler's samples bit for bit (``previous_mh``).

Every test runs twice: with the numba-compiled walk (``core.mh_compiled``) and with the numpy
block walk that ``core.mh`` falls back to without numba. The step-by-step sampler is the slow
part, and its samples do not depend on the engine: ``_reference`` computes each case's once and
both runs compare with it.
"""

import functools
import itertools

import numpy as np
from pref_learning_ros.core import mh
from pref_learning_ros.core.mh import mh_samples, MHSettings
import previous_mh
import pytest


def _case(seed: int, d: int, n: int, n_same: int, cone: bool):
    rng = np.random.default_rng(seed)
    psi = rng.normal(scale=3.0, size=(n, d))
    same = rng.normal(scale=1.0, size=(n_same, d)) if n_same else None
    g = None
    if cone:      # an admissible cone around a random direction (one row may be all zero)
        g = np.vstack((np.abs(rng.normal(size=d)), np.eye(d)[:2] * rng.choice([-1, 1])))
        if seed % 3 == 0:
            g = np.vstack((g, np.zeros(d)))
    return psi, same, g


@functools.lru_cache(maxsize=None)
def _reference(d: int, n: int, n_same: int, cone: bool, seed: int) -> np.ndarray:
    """Return the step-by-step sampler's samples of one case (read-only: both engines use them)."""
    psi, same, g = _case(1000 * d + 10 * n + seed, d, n, n_same, cone)
    old = previous_mh.mh_samples(psi, d, np.random.default_rng(seed), g, same_rows=same)
    old.setflags(write=False)
    return old


@pytest.fixture(autouse=True, params=['compiled', 'numpy'])
def engine(request, monkeypatch):
    """Run the test with the compiled walk, then with the numpy block walk."""
    if request.param == 'compiled':
        assert mh.walk_kernel() is not None, 'numba is a dependency: the compiled walk must load'
    else:
        monkeypatch.setattr(mh, 'walk_kernel', lambda: None)
    return request.param


CASES = list(itertools.product((4, 10), (0, 1, 3, 7, 10, 12), (0, 2), (False, True)))


@pytest.mark.parametrize('d, n, n_same, cone', CASES)
def test_samples_are_bitwise_the_step_by_step_ones(d, n, n_same, cone):
    for seed in range(3):
        psi, same, g = _case(1000 * d + 10 * n + seed, d, n, n_same, cone)
        new = mh_samples(psi, d, np.random.default_rng(seed), g, same_rows=same)
        assert np.array_equal(new, _reference(d, n, n_same, cone, seed))


def test_the_generator_is_left_where_the_step_by_step_sampler_leaves_it():
    psi, _, _ = _case(7, 4, 5, 0, False)
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    mh_samples(psi, 4, a)
    previous_mh.mh_samples(psi, 4, b)
    assert a.random() == b.random()


@pytest.mark.parametrize('d', [1, 2, 3, 19])
def test_other_dimensions_settings_and_empty_history(d):
    settings = MHSettings(step=0.5, burn=300, thin=5, samples=700)
    for seed, n in itertools.product(range(2), (0, 6)):
        psi, _, _ = _case(seed, d, n, 0, False)
        for s in (settings, MHSettings()):
            new = mh_samples(psi, d, np.random.default_rng(seed), settings=s)
            old = previous_mh.mh_samples(psi, d, np.random.default_rng(seed), settings=s)
            assert np.array_equal(new, old)


def test_huge_and_non_finite_rows_fall_back_to_the_exact_step():
    d = 4
    rng = np.random.default_rng(5)
    for psi in (rng.normal(scale=1e4, size=(6, d)), np.vstack((np.ones(d) * np.inf, np.eye(d)))):
        new = mh_samples(psi, d, np.random.default_rng(1))
        old = previous_mh.mh_samples(psi, d, np.random.default_rng(1))
        assert np.array_equal(new, old, equal_nan=True)


@pytest.mark.parametrize('margin', [1e-3, 0.3, np.inf])
def test_every_exact_fallback_path_gives_the_same_samples(monkeypatch, margin):
    """A wide margin sends many (np.inf: all) decisions to the exact step-by-step test."""
    monkeypatch.setattr(mh, '_MARGIN', margin)
    for d, n, n_same, cone in [(4, 10, 0, False), (10, 6, 2, True), (4, 0, 0, True)]:
        psi, same, g = _case(d + n, d, n, n_same, cone)
        new = mh_samples(psi, d, np.random.default_rng(2), g, same_rows=same)
        old = previous_mh.mh_samples(psi, d, np.random.default_rng(2), g, same_rows=same)
        assert np.array_equal(new, old)
