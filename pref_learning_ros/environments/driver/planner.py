"""
Optimal Driver trajectories for a weight: multi-start L-BFGS-B plus the look-up step.

As EAL's ``compute_best`` does: maximise ``R = φ(controls)·w`` over the 10 controls in
[−1, 1] with scipy's L-BFGS-B from several starts, keep the best, then compare with every
trajectory of a pool of pre-sampled trajectories and take any that is better (the look-up table
step). Here the gradient is the analytic one of ``dynamics.backprop``; and the pool's best
trajectory for ``w`` is also used as one of the starts, so the optimum is never worse than the
pool.

The random starts for a weight are drawn from a generator seeded by ``(seed, hash of w)``, so
``optimal_path(w)`` is a deterministic function of ``w`` (independent of batching or of which
process computes it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import pathlib
from typing import Optional, Sequence
import zlib

import numpy as np
from pref_learning_ros.cache import load_arrays
from pref_learning_ros.core.blas_threads import single_thread
from pref_learning_ros.core.model import check_weights, Path, Sense
from pref_learning_ros.environments.driver import search
from pref_learning_ros.environments.driver.simulator import (check_controls, DriverEnv, DT,
                                                             N_CONTROLS, STEPS)


@dataclass(frozen=True)
class DriverPath(Path):
    """
    A Driver trajectory: robot poses (x, y, heading) at t = 1..50 with their times.

    ``controls`` are the 10 robot controls; ``human_poses`` is the other car's (50, 3) track at
    the same times, so that a viewer can draw the situation.
    """

    controls: Optional[np.ndarray] = field(default=None, compare=False)
    human_poses: Optional[np.ndarray] = field(default=None, compare=False)


@dataclass
class Pool:
    """Pre-sampled trajectories for the look-up step: controls (M, 10) and features (M, d)."""

    controls: np.ndarray
    features: np.ndarray
    source: Optional[tuple[str, str]] = None   # (cache file, key): pickles as a reference

    def __post_init__(self) -> None:
        if self.controls.shape[0] != self.features.shape[0]:
            raise ValueError('pool controls and features must have the same number of rows')

    def __getstate__(self) -> dict:
        if self.source is None:
            return dict(vars(self))
        return {'source': self.source}          # workers re-read (and verify) the cache file

    def __setstate__(self, state: dict) -> None:
        if 'controls' not in state:
            path, key = state['source']
            arr = load_arrays(pathlib.Path(path), key, ('controls', 'features'), mmap=True)
            state = {'controls': arr['controls'], 'features': arr['features'],
                     'source': state['source']}
        vars(self).update(state)

    @property
    def size(self) -> int:
        return int(self.controls.shape[0])

    def best(self, weights: np.ndarray, chunk: int = 100_000) -> tuple[np.ndarray, np.ndarray]:
        """Return, per row of ``weights`` (K, d), the best pool index and its reward."""
        w = np.atleast_2d(weights)
        best_val = np.full(w.shape[0], -np.inf)
        best_idx = np.zeros(w.shape[0], dtype=np.int64)
        for lo in range(0, self.size, chunk):
            r = self.features[lo:lo + chunk] @ w.T                     # (m, K)
            i = np.argmax(r, axis=0)
            v = r[i, np.arange(w.shape[0])]
            better = v > best_val
            best_val = np.where(better, v, best_val)
            best_idx = np.where(better, i + lo, best_idx)
        return best_idx, best_val

    def top(self, w: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Return the ``k`` best pool indices for one weight vector (best first) and rewards."""
        r = self.features @ w
        k = min(int(k), r.shape[0])
        idx = _top_without_ties(r, k)
        if idx is None:                          # ties at the cut: the full partition decides
            idx = np.argpartition(-r, k - 1)[:k]
            idx = idx[np.argsort(-r[idx], kind='stable')]
        return idx, r[idx]


_SAMPLE = 1 << 14          # rewards the cut-off is first estimated on (a prefix of the pool)


def _top_without_ties(r: np.ndarray, k: int) -> Optional[np.ndarray]:
    """
    Return the indices of the ``k`` largest of ``r``, best first, or None if ties make it moot.

    The ``k``-th largest of a prefix bounds the ``k``-th largest of all from below, so only the
    few rewards at or above it need partitioning (a 1M pool: ~500 instead of 10⁶). Without ties
    the answer is unique, hence exactly what the full ``argpartition`` + stable sort returns;
    with a tie anywhere in the top ``k`` the caller falls back to that full sort.
    """
    if k < 1 or r.shape[0] <= _SAMPLE:
        return None
    cut = np.partition(r[:_SAMPLE], _SAMPLE - k)[_SAMPLE - k]
    if not np.isfinite(cut):
        return None
    cand = np.flatnonzero(r >= cut)
    v = r[cand]
    sel = np.argpartition(-v, k - 1)[:k]
    sel = sel[np.argsort(-v[sel], kind='stable')]
    top = v[sel]
    if np.count_nonzero(v >= top[-1]) != k or np.any(top[1:] == top[:-1]):
        return None
    return cand[sel]


def weight_seed(seed: int, w: np.ndarray) -> np.random.Generator:
    """Return a generator that depends only on ``seed`` and the bytes of ``w``."""
    key = zlib.crc32(np.ascontiguousarray(w, dtype=np.float64).tobytes())
    return np.random.default_rng(np.random.SeedSequence([int(seed), key]))


class DriverPlanner:
    """
    Reward-maximising Driver trajectories (``optimal_path``/``optimal_paths`` like lattice).

    The Driver reward is multi-modal (every lane crossing makes a ridge), so the search has two
    stages, both on the analytic gradient:

    1. *screening*: ``starts`` uniform random control vectors plus the pool's ``pool_starts``
       best trajectories are improved together, as one batch, by ``screen_iters`` steps of
       projected Adam ascent inside [−1, 1] (one vectorised simulation per step);
    2. *polishing*: the ``polish`` best screened candidates are each run to convergence with
       ``scipy.optimize.minimize(method='L-BFGS-B', jac=True)`` within the bounds.

    The best polished result is then compared against the whole pool (the look-up step).
    ``optimal_controls_many`` runs both stages for several weights together (one batch for the
    screening of all their starts, the L-BFGS-B problems in lock step, ``search``), each weight
    getting bit for bit its ``optimal_controls`` answer.
    """

    sense = Sense.REWARD
    batch_exact = True        # each weight's search is its own, batched or not (``search``)

    def __init__(self, env: DriverEnv, pool: Optional[Pool] = None, starts: int = 64,
                 pool_starts: int = 8, screen_iters: int = 100, polish: int = 3,
                 seed: int = 0, maxiter: int = 300, ftol: float = 1e-14, gtol: float = 1e-10,
                 step: float = 0.1):
        if starts < 0 or pool_starts < 0 or polish < 1 or screen_iters < 0:
            raise ValueError('starts, pool_starts and screen_iters must be >= 0, polish >= 1')
        if starts == 0 and (pool is None or pool_starts == 0):
            raise ValueError('need at least one start: starts >= 1, or a pool and pool_starts')
        if pool is not None and pool.features.shape[1] != env.dim:
            raise ValueError(f'pool has {pool.features.shape[1]} features, the environment '
                             f'{env.dim}')
        self.env = env
        self.pool = pool
        self.starts = int(starts)
        self.pool_starts = int(pool_starts) if pool is not None else 0
        self.screen_iters = int(screen_iters)
        self.polish = int(polish)
        self.seed = int(seed)
        self.step = float(step)
        self.options = {'maxiter': int(maxiter), 'ftol': float(ftol), 'gtol': float(gtol)}
        self.dim = env.dim
        self.feature_names = env.feature_names
        self.human_poses = env.human[:, :3].copy()
        self.times = DT * np.arange(1, STEPS + 1)

    def settings(self) -> dict:
        """Return what (besides the pool) changes this planner's answers, for cache keys."""
        return {'starts': self.starts, 'pool_starts': self.pool_starts,
                'screen_iters': self.screen_iters, 'polish': self.polish, 'seed': self.seed,
                'step': self.step, **self.options}

    # -- public interface -----------------------------------------------------------------

    def optimal_controls(self, weights: np.ndarray) -> tuple[np.ndarray, float]:
        """Return the best controls found for one weight vector, and their reward ``φ·w``."""
        w = check_weights(weights, self.dim)
        if w.ndim != 1:
            raise ValueError('optimal_controls takes one weight vector; use optimal_paths')
        return self._solve(w[None, :])[0]

    def optimal_controls_many(self, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Return ``optimal_controls`` of each row of ``weights`` (K, d): controls (K, 10), (K,).

        The weights are searched together (one batched simulation per screening step and per
        round of L-BFGS-B, see ``search``), which is cheaper than one at a time and gives each
        weight bit for bit the answer it gets alone.
        """
        best = self._solve(np.atleast_2d(check_weights(weights, self.dim)))
        if any(c is None for c, _ in best):
            raise ValueError('no finite reward for some weight (NaN objective?)')
        return (np.array([c for c, _ in best]).reshape(-1, N_CONTROLS),
                np.array([r for _, r in best], dtype=float))

    def _solve(self, w: np.ndarray) -> list[tuple[Optional[np.ndarray], float]]:
        """Return the best controls (None if none has a reward > −∞) and reward per row."""
        if w.shape[0] == 0:
            return []
        starts, pool_best = [], []
        for row in w:
            rng = weight_seed(self.seed, row)
            x0 = [rng.uniform(-1.0, 1.0, (self.starts, N_CONTROLS))]
            if self.pool is not None:
                idx, val = self.pool.top(row, max(self.pool_starts, 1))
                pool_best.append((int(idx[0]), float(val[0])))
                x0.insert(0, self.pool.controls[idx[:self.pool_starts]])
            starts.append(np.vstack(x0))
        with single_thread():
            screened = search.screen(self.env, w, starts, self.screen_iters, self.step)
            jobs = [(j, cand[k]) for j, (cand, r) in enumerate(screened)
                    for k in np.argsort(-r, kind='stable')[:self.polish]]
            polished = search.polish(self.env, w, jobs, self.options)
        best: list = [(None, -np.inf)] * w.shape[0]
        for (j, _), (c, rk) in zip(jobs, polished):     # the first best, in screening order
            if rk > best[j][1]:
                best[j] = c, rk
        for j, (i0, pool_val) in enumerate(pool_best):  # the look-up table step
            if pool_val > best[j][1]:
                best[j] = self.pool.controls[i0].copy(), pool_val
        return best

    def optimal_path(self, weights: np.ndarray) -> DriverPath:
        """Return the reward-maximising trajectory for one weight vector."""
        return self.path_of(self.optimal_controls(weights)[0])

    def optimal_paths(self, weights: np.ndarray) -> list[DriverPath]:
        """Return one optimal trajectory per row of ``weights``."""
        w = np.atleast_2d(check_weights(weights, self.dim))
        return [self.path_of(c) for c in self.optimal_controls_many(w)[0]]

    def path_of(self, controls: Sequence[float] | np.ndarray) -> DriverPath:
        """Return the trajectory (poses, times, features, human track) of one control vector."""
        c = check_controls(controls)[0]
        states = self.env.simulate(c)[0]
        return DriverPath(poses=states[:, :3], features=self.env.features(c), times=self.times,
                          controls=c, human_poses=self.human_poses)

    def paths_of(self, controls: np.ndarray, features: Optional[np.ndarray] = None
                 ) -> list[DriverPath]:
        """Return the trajectories of a batch of controls (features recomputed unless given)."""
        c = check_controls(controls)
        states = self.env.simulate(c)
        feats = self.env.features(c) if features is None else np.asarray(features, float)
        return [DriverPath(poses=states[k, :, :3], features=feats[k], times=self.times,
                           controls=c[k], human_poses=self.human_poses)
                for k in range(c.shape[0])]
