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
from pref_learning_ros.environments.driver.simulator import (check_controls, DriverEnv, DT,
                                                             N_CONTROLS, rollout, STEPS)
from scipy.optimize import minimize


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
    """

    sense = Sense.REWARD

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
        rng = weight_seed(self.seed, w)
        x0 = [rng.uniform(-1.0, 1.0, (self.starts, N_CONTROLS))]
        pool_val = -np.inf
        if self.pool is not None:
            idx, val = self.pool.top(w, max(self.pool_starts, 1))
            pool_val = float(val[0])
            x0.insert(0, self.pool.controls[idx[:self.pool_starts]])
        best_c, best_r = None, -np.inf
        with single_thread():
            cand, r = self._screen(w, np.vstack(x0))
            for k in np.argsort(-r, kind='stable')[:self.polish]:
                c, rk = self._lbfgs(w, cand[k])
                if rk > best_r:
                    best_c, best_r = c, rk
        if self.pool is not None and pool_val > best_r:       # the look-up table step
            best_c, best_r = self.pool.controls[idx[0]].copy(), pool_val
        return best_c, best_r

    def optimal_path(self, weights: np.ndarray) -> DriverPath:
        """Return the reward-maximising trajectory for one weight vector."""
        return self.path_of(self.optimal_controls(weights)[0])

    def optimal_paths(self, weights: np.ndarray) -> list[DriverPath]:
        """Return one optimal trajectory per row of ``weights``."""
        w = np.atleast_2d(check_weights(weights, self.dim))
        return [self.optimal_path(row) for row in w]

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

    # -- internals ------------------------------------------------------------------------

    def _screen(self, w: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Projected Adam ascent on a batch of starts; returns the end points and rewards."""
        env = self.env
        x = np.array(x, dtype=float)          # updated in place below
        m = np.zeros_like(x)
        v = np.zeros_like(x)
        t1 = np.empty_like(x)
        t2 = np.empty_like(x)
        b1, b2 = 0.9, 0.999
        n = self.screen_iters
        for k in range(1, n + 1):
            g = env._grad(x, w)
            # x = clip(x + lr (m / (1 - b1^k)) / (sqrt(v / (1 - b2^k)) + 1e-8), -1, 1) with
            # m = b1 m + (1 - b1) g, v = b2 v + (1 - b2) g g: the same operations, in place
            _add(_mul(m, b1, out=m), _mul(g, 1.0 - b1, out=t1), out=m)
            _add(_mul(v, b2, out=v), _mul(_mul(g, 1.0 - b2, out=t1), g, out=t1), out=v)
            lr = self.step * (1.0 - k / (n + 1.0))
            _add(_sqrt(_div(v, 1.0 - b2 ** k, out=t2), out=t2), 1e-8, out=t2)
            _div(_mul(_div(m, 1.0 - b1 ** k, out=t1), lr, out=t1), t2, out=t1)
            _clip_unit(_add(x, t1, out=x))
        return x, env._features(rollout(x, env.robot_x0))[0] @ w

    def _lbfgs(self, w: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, float]:
        env = self.env
        last: list = [None, None]              # the last point evaluated and its features

        def fun(c: np.ndarray) -> tuple[float, np.ndarray]:
            cc = _clip_unit(np.array(c, dtype=float).reshape(1, N_CONTROLS))
            r, g, phi = env._reward_grad_features(cc, w)
            last[:] = cc, phi
            return -float(r[0]), -g[0]

        res = minimize(fun, np.asarray(start, dtype=float), jac=True, method='L-BFGS-B',
                       bounds=[(-1.0, 1.0)] * N_CONTROLS,
                       options=self.options)
        c = np.clip(res.x, -1.0, 1.0)
        if last[0] is not None and last[0].tobytes() == c.tobytes():
            phi = last[1][0]                   # the features of c, as computed for the solve
        else:
            phi = env.features(c)
        return c, float(phi @ w)


_add, _mul, _div, _sqrt = np.add, np.multiply, np.divide, np.sqrt


def _clip_unit(x: np.ndarray) -> np.ndarray:
    """Clip ``x`` to [−1, 1] in place (the values of ``np.clip(x, -1.0, 1.0)``)."""
    return np.minimum(np.maximum(x, -1.0, out=x), 1.0, out=x)
