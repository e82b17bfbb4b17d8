"""
The two search stages of ``DriverPlanner``, for several weight vectors at once.

*Screening* improves every weight's starts by projected Adam ascent, all of them as one batch
(one simulation per step, each row with its own weight vector); *polishing* runs L-BFGS-B
from the best screened candidates, all of them in lock step (``lbfgsb.minimize_all``: one
batched objective call per round). Every operation of the objective acts on each row alone, so
a row's values are bit for bit those of a batch of one: a weight's answer does not depend on
which weights it is solved with.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from pref_learning_ros.environments.driver.lbfgsb import minimize_all
from pref_learning_ros.environments.driver.simulator import DriverEnv, rollout

__all__ = ['polish', 'screen']

_add, _mul, _div, _sqrt = np.add, np.multiply, np.divide, np.sqrt


def clip_unit(x: np.ndarray) -> np.ndarray:
    """Clip ``x`` to [−1, 1] in place (the values of ``np.clip(x, -1.0, 1.0)``)."""
    return np.minimum(np.maximum(x, -1.0, out=x), 1.0, out=x)


def screen(env: DriverEnv, weights: np.ndarray, starts: Sequence[np.ndarray], iters: int,
           step: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """
    Return, per weight, its screened starts and their rewards ``φ·w``.

    ``starts[j]`` (S_j, 10) are the starts of weight ``weights[j]``. Each weight's end points
    and rewards are those of screening its starts alone (the rewards by one ``(S_j, d) @ (d,)``
    product per weight, as there).
    """
    counts = [s.shape[0] for s in starts]
    x = np.vstack(starts).astype(float)                 # updated in place below
    w_rows = weights[0] if len(counts) == 1 else np.repeat(weights, counts, axis=0)
    m = np.zeros_like(x)
    v = np.zeros_like(x)
    t1 = np.empty_like(x)
    t2 = np.empty_like(x)
    b1, b2 = 0.9, 0.999
    for k in range(1, iters + 1):
        g = env._grad(x, w_rows)
        # x = clip(x + lr (m / (1 - b1^k)) / (sqrt(v / (1 - b2^k)) + 1e-8), -1, 1) with
        # m = b1 m + (1 - b1) g, v = b2 v + (1 - b2) g g: the same operations, in place
        _add(_mul(m, b1, out=m), _mul(g, 1.0 - b1, out=t1), out=m)
        _add(_mul(v, b2, out=v), _mul(_mul(g, 1.0 - b2, out=t1), g, out=t1), out=v)
        lr = step * (1.0 - k / (iters + 1.0))
        _add(_sqrt(_div(v, 1.0 - b2 ** k, out=t2), out=t2), 1e-8, out=t2)
        _div(_mul(_div(m, 1.0 - b1 ** k, out=t1), lr, out=t1), t2, out=t1)
        clip_unit(_add(x, t1, out=x))
    phi = env._features(rollout(x, env.robot_x0))[0]
    out, lo = [], 0
    for j, n in enumerate(counts):
        out.append((x[lo:lo + n], phi[lo:lo + n].copy() @ weights[j]))
        lo += n
    return out


def polish(env: DriverEnv, weights: np.ndarray, jobs: Sequence[tuple[int, np.ndarray]],
           options: dict) -> list[tuple[np.ndarray, float]]:
    """
    Return, per job ``(j, start)``, the L-BFGS-B optimum of weight ``j`` and its reward.

    Each job minimises ``−φ(clip(c))·w_j`` from ``start`` within [−1, 1] as
    ``scipy.optimize.minimize(..., jac=True, method='L-BFGS-B')`` does; the reward is that of
    the clipped end point, ``φ(c)·w_j`` as a (d,) product.
    """
    owner = np.array([j for j, _ in jobs], dtype=np.int64)
    last: dict[int, tuple[bytes, np.ndarray]] = {}       # job: its last point and features

    def evaluate(ids: list, x: np.ndarray) -> tuple[list, np.ndarray]:
        cc = clip_unit(x)
        w = weights[owner[ids[0]]] if len(ids) == 1 else weights[owner[ids]]
        r, g, phi = env._reward_grad_features(cc, w)
        for k, i in enumerate(ids):
            last[i] = cc[k].tobytes(), phi[k]
        return [-float(rk) for rk in r], -g

    def fun_one(i: int):
        return lambda c: (lambda f, g: (f[0], g[0]))(*evaluate([i], c[None, :]))

    ends = minimize_all(evaluate, fun_one, [s for _, s in jobs], -1.0, 1.0, options)
    out = []
    for i, x in enumerate(ends):
        c = np.clip(x, -1.0, 1.0)
        seen = last.get(i)
        phi = seen[1].copy() if seen is not None and seen[0] == c.tobytes() else env.features(c)
        out.append((c, float(phi @ weights[owner[i]])))
    return out
