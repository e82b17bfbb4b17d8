"""The Driver look-up pool's top-k: the prefix-bounded partition equals the full sort."""

import numpy as np
from pref_learning_ros.environments.driver.planner import _SAMPLE, _top_without_ties, Pool
import pytest


def full_sort_top(features: np.ndarray, w: np.ndarray, k: int) -> tuple:
    """Partition all rewards, then sort the chosen few stably (the plain way)."""
    r = features @ w
    idx = np.argpartition(-r, k - 1)[:k]
    idx = idx[np.argsort(-r[idx], kind='stable')]
    return idx, r[idx]


def make_pool(features: np.ndarray) -> Pool:
    return Pool(np.zeros((features.shape[0], 1)), features)


@pytest.mark.parametrize('k', [1, 3, 8])
def test_top_equals_the_full_sort_on_random_pools(k):
    rng = np.random.default_rng(k)
    feats = rng.normal(size=(3 * _SAMPLE + 17, 4))
    pool = make_pool(feats)
    for w in rng.normal(size=(40, 4)):
        got, want = pool.top(w, k), full_sort_top(feats, w, k)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
        assert _top_without_ties(feats @ w, k) is not None      # the fast path was taken


def test_best_rows_beyond_the_prefix_are_found():
    """The prefix only bounds the cut: winners may all lie after it."""
    rng = np.random.default_rng(0)
    feats = rng.uniform(-1, 0, size=(2 * _SAMPLE, 2))
    feats[-5:] = [[3, 0], [5, 0], [4, 0], [1, 0], [2, 0]]
    idx, val = make_pool(feats).top(np.array([1.0, 0.0]), 4)
    n = feats.shape[0]
    assert idx.tolist() == [n - 4, n - 3, n - 5, n - 1] and val.tolist() == [5, 4, 3, 2]


def test_ties_fall_back_to_the_full_sort():
    rng = np.random.default_rng(1)
    feats = rng.uniform(-1, 0, size=(2 * _SAMPLE, 2))
    feats[[10, 20_000, 30_000]] = [2.0, 0.0]       # a three-way tie for first place
    w = np.array([1.0, 0.0])
    assert _top_without_ties(feats @ w, 2) is None
    got, want = make_pool(feats).top(w, 2), full_sort_top(feats, w, 2)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


def test_small_pools_and_large_k_use_the_full_sort():
    feats = np.random.default_rng(2).normal(size=(100, 3))
    w = np.ones(3)
    assert _top_without_ties(feats @ w, 3) is None
    for k in (1, 100, 500):
        got, want = make_pool(feats).top(w, k), full_sort_top(feats, w, min(k, 100))
        assert np.array_equal(got[0], want[0])
