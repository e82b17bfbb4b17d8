"""
Driver banks on disk: the random-trajectory pool and the global Ω, built once and cached.

Two files per scenario, both ``.npz`` under ``cache.cache_dir()`` (``$PREF_LEARNING_CACHE``,
default ``~/.cache/pref_learning_ros``):

* the **pool**: ``pool_size`` trajectories with uniform random controls (the optimiser's
  look-up table and the Entropy baseline's pre-samples), with their features;
* the **bank**: ``n_weights`` weights from the scenario's weight space with their optimal
  trajectories (``DriverPlanner`` with the pool as look-up table).

Each file is named and keyed by a SHA-256 of everything that changes its content: the
environment (features, start states, normalisation), the sizes, the seed, the planner settings,
the pool it used, and ``CODE_VERSION``. On load the stored key and a checksum of every array are
verified; a corrupt, truncated, stale or foreign file is reported, deleted and rebuilt, never
used. Writes are atomic (temporary file, then rename).
"""

from __future__ import annotations

from pathlib import Path as FsPath
from typing import Any, Optional

import numpy as np
from pref_learning_ros.cache import cache_dir, cached_arrays, content_key
from pref_learning_ros.core.blas_threads import single_threaded_children
from pref_learning_ros.core.model import WeightSpace
from pref_learning_ros.environments.driver.planner import DriverPlanner, Pool
from pref_learning_ros.environments.driver.simulator import (DriverEnv, N_CONTROLS,
                                                             random_controls)

# Bump whenever the simulator, the features or the optimiser change what a file would hold.
CODE_VERSION = 'driver-bank-1'


# -- the random pool -----------------------------------------------------------------------


def pool_settings(env: DriverEnv, size: int, seed: int) -> dict[str, Any]:
    return {'kind': 'driver-pool', 'env': env.settings(), 'size': int(size), 'seed': int(seed)}


def build_pool(env: DriverEnv, size: int, seed: int, chunk: int = 100_000) -> Pool:
    """``size`` uniform random control vectors (seeded) and their features."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x9001]))
    controls = random_controls(rng, int(size))
    feats = np.empty((controls.shape[0], env.dim))
    for lo in range(0, controls.shape[0], chunk):
        feats[lo:lo + chunk] = env.features(controls[lo:lo + chunk])
    return Pool(controls, feats)


def load_pool(env: DriverEnv, size: int, seed: int, directory: Optional[FsPath] = None,
              name: str = 'driver', rebuild: bool = False) -> Pool:
    """Return the cached pool for these settings (built and saved if missing or invalid)."""
    settings = pool_settings(env, size, seed)
    key = content_key(settings, CODE_VERSION)
    path = (directory or cache_dir()) / f'{name}-pool-{key[:16]}.npz'

    def build() -> dict[str, np.ndarray]:
        pool = build_pool(env, size, seed)
        return {'controls': pool.controls, 'features': pool.features}

    arr = cached_arrays(path, key, settings, ('controls', 'features'), build, rebuild,
                        mmap=True)
    return Pool(arr['controls'], arr['features'], source=(str(path), key))


# -- the global bank of optimal trajectories ---------------------------------------------------

_WORKER: dict[str, Any] = {}


def _init_worker(planner: DriverPlanner) -> None:
    _WORKER['planner'] = planner


def _solve(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return _WORKER['planner'].optimal_controls_many(w)


SOLVE_BLOCK = 10      # weights searched together (``optimal_controls_many``: the same answers)


def solve_all(planner: DriverPlanner, weights: np.ndarray, jobs: int = 1,
              progress: bool = False, desc: str = 'bank') -> tuple[np.ndarray, np.ndarray]:
    """
    Optimal controls (N, 10) and rewards (N,) for every weight, over ``jobs`` processes.

    Each weight's answer depends only on the weight and the planner (its starts are seeded by
    the weight), so the result does not depend on ``jobs``.
    """
    weights = np.atleast_2d(weights)
    n = weights.shape[0]
    bar = _bar(n, desc) if progress else None
    blocks = [weights[lo:lo + SOLVE_BLOCK] for lo in range(0, n, SOLVE_BLOCK)]
    out: list[tuple[np.ndarray, np.ndarray]] = []
    try:
        if jobs > 1 and len(blocks) > 1:
            import multiprocessing as mp
            # spawned workers, one BLAS thread each: idle BLAS threads would spin and steal
            # the other worker's core (a cached pool travels as a file reference)
            with single_threaded_children():
                pool = mp.get_context('spawn').Pool(jobs, initializer=_init_worker,
                                                    initargs=(planner,))
            with pool:
                for res in pool.imap(_solve, blocks):
                    out.append(res)
                    if bar:
                        bar.update(res[0].shape[0])
        else:
            for ws in blocks:
                out.append(planner.optimal_controls_many(ws))
                if bar:
                    bar.update(ws.shape[0])
    finally:
        if bar:
            bar.close()
    if not out:
        return np.empty((0, N_CONTROLS)), np.empty(0)
    return np.concatenate([c for c, _ in out]), np.concatenate([r for _, r in out])


def _bar(total: int, desc: str):
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc=desc, unit='weight', dynamic_ncols=True)


def bank_settings(env: DriverEnv, planner: DriverPlanner, space: WeightSpace, n_weights: int,
                  seed: int, pool_key: Optional[str]) -> dict[str, Any]:
    return {'kind': 'driver-bank', 'env': env.settings(), 'planner': planner.settings(),
            'weights': {'kind': space.kind, 'dim': space.dim,
                        'lower': None if space.lower is None else space.lower.tolist(),
                        'upper': None if space.upper is None else space.upper.tolist()},
            'n_weights': int(n_weights), 'seed': int(seed), 'pool': pool_key}


def bank_weights(space: WeightSpace, n_weights: int, seed: int) -> np.ndarray:
    """Draw the global bank's weights: ``n_weights`` draws from ``space`` (seeded)."""
    return space.sample(np.random.default_rng(np.random.SeedSequence([int(seed), 0xBA2C])),
                        int(n_weights))


def load_bank(planner: DriverPlanner, space: WeightSpace, n_weights: int, seed: int,
              pool_key: Optional[str], directory: Optional[FsPath] = None,
              name: str = 'driver', jobs: int = 1, progress: bool = False,
              rebuild: bool = False) -> dict[str, np.ndarray]:
    """Return the cached global bank: weights (N, d), controls (N, 10), features (N, d)."""
    settings = bank_settings(planner.env, planner, space, n_weights, seed, pool_key)
    key = content_key(settings, CODE_VERSION)
    path = (directory or cache_dir()) / f'{name}-bank-{key[:16]}.npz'

    def build() -> dict[str, np.ndarray]:
        w = bank_weights(space, n_weights, seed)
        controls, _ = solve_all(planner, w, jobs=jobs, progress=progress,
                                desc=f'{name} bank')
        return {'weights': w, 'controls': controls,
                'features': planner.env.features(controls)}

    return cached_arrays(path, key, settings, ('weights', 'controls', 'features'), build, rebuild)


def pool_key_of(env: DriverEnv, size: int, seed: int) -> str:
    return content_key(pool_settings(env, size, seed), CODE_VERSION)
