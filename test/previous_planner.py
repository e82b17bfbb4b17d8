"""
Driver trajectory optimisation as it was before the planner-speed work (8c3b07f), frozen.

The rollout, features, adjoints and reverse mode of ``environments/driver`` and the
screening / L-BFGS-B stages of ``DriverPlanner.optimal_controls``, copied unchanged, so that
``test_driver_planner_bitwise.py`` can check that the current planner returns the same controls
and reward bit for bit and ``benchmarks/bench_driver.py`` can time the two side by side. The
pool look-up (``Pool.top``) and the seeding are the current planner's own. Do not optimise this
file.
"""

from __future__ import annotations

import numpy as np
from pref_learning_ros.core.blas_threads import single_thread
from pref_learning_ros.core.model import check_weights
from pref_learning_ros.environments.driver.dynamics import (_DECAY, _GAIN, BLOCK_STEPS,
                                                            check_controls, DT, N_BLOCKS,
                                                            N_CONTROLS, STEPS)
from pref_learning_ros.environments.driver.features import INV_T, LANE_WIDTH
from pref_learning_ros.environments.driver.planner import weight_seed
from scipy.optimize import minimize


def optimal_controls(planner, weights: np.ndarray) -> tuple[np.ndarray, float]:
    """Return the best controls and reward for one weight, as 8c3b07f computed them."""
    w = check_weights(weights, planner.dim)
    rng = weight_seed(planner.seed, w)
    x0 = [rng.uniform(-1.0, 1.0, (planner.starts, N_CONTROLS))]
    pool_val = -np.inf
    if planner.pool is not None:
        idx, val = planner.pool.top(w, max(planner.pool_starts, 1))
        pool_val = float(val[0])
        x0.insert(0, planner.pool.controls[idx[:planner.pool_starts]])
    best_c, best_r = None, -np.inf
    with single_thread():
        cand, r = _screen(planner, w, np.vstack(x0))
        for k in np.argsort(-r, kind='stable')[:planner.polish]:
            c, rk = _lbfgs(planner, w, cand[k])
            if rk > best_r:
                best_c, best_r = c, rk
    if planner.pool is not None and pool_val > best_r:
        best_c, best_r = planner.pool.controls[idx[0]].copy(), pool_val
    return best_c, best_r


def _screen(planner, w: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    env = planner.env
    m = np.zeros_like(x)
    v = np.zeros_like(x)
    b1, b2 = 0.9, 0.999
    n = planner.screen_iters
    for k in range(1, n + 1):
        _, g = reward_and_grad(env, x, w)
        m = b1 * m + (1.0 - b1) * g
        v = b2 * v + (1.0 - b2) * g * g
        lr = planner.step * (1.0 - k / (n + 1.0))
        x = np.clip(x + lr * (m / (1.0 - b1 ** k)) / (np.sqrt(v / (1.0 - b2 ** k)) + 1e-8),
                    -1.0, 1.0)
    return x, features(env, x) @ w


def _lbfgs(planner, w: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, float]:
    env = planner.env

    def fun(c: np.ndarray) -> tuple[float, np.ndarray]:
        r, g = reward_and_grad(env, np.clip(c, -1.0, 1.0)[None, :], w)
        return -float(r[0]), -g[0]

    res = minimize(fun, np.asarray(start, dtype=float), jac=True, method='L-BFGS-B',
                   bounds=[(-1.0, 1.0)] * N_CONTROLS, options=planner.options)
    c = np.clip(res.x, -1.0, 1.0)
    return c, float(features(env, c) @ w)


def features(env, controls: np.ndarray) -> np.ndarray:
    """``DriverEnv.features`` (one chunk) as 8c3b07f computed it."""
    single = np.asarray(controls).ndim == 1
    c = check_controls(controls)
    out = _features(env, _rollout(c, env.robot_x0))[0]
    return out[0] if single else out


def reward_and_grad(env, c: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``DriverEnv._reward_and_grad`` as 8c3b07f computed it."""
    w = np.broadcast_to(np.asarray(weights, dtype=float), (c.shape[0], env.dim))
    ro = _rollout(c, env.robot_x0)
    phi, adj = _features(env, ro, coef=w)
    return np.einsum('nd,nd->n', phi, w), _backprop(ro, *adj)


# -- dynamics -------------------------------------------------------------------------------

def _rollout(controls: np.ndarray, x0) -> dict:
    n = controls.shape[0]
    x0_, y0_, th0, v0 = (float(a) for a in x0)
    steer = np.repeat(controls[:, 0::2], BLOCK_STEPS, axis=1)
    v = v0 * _DECAY[None, :] + _small_matmul(controls[:, 1::2], _GAIN)
    dv = DT * v[:, :STEPS]
    th = np.empty((n, STEPS + 1))
    th[:, 0] = th0
    np.cumsum(dv * steer, axis=1, out=th[:, 1:])
    th[:, 1:] += th0
    x = np.empty_like(th)
    y = np.empty_like(th)
    x[:, 0] = x0_
    y[:, 0] = y0_
    np.cumsum(dv * np.cos(th[:, :STEPS]), axis=1, out=x[:, 1:])
    np.cumsum(dv * np.sin(th[:, :STEPS]), axis=1, out=y[:, 1:])
    x[:, 1:] += x0_
    y[:, 1:] += y0_
    return {'x': x, 'y': y, 'th': th, 'v': v, 'steer': steer}


def _small_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a @ b if a.shape[0] >= 4096 else np.einsum('ij,jk->ik', a, b)


def _revcumsum(a: np.ndarray) -> np.ndarray:
    return np.cumsum(a[:, ::-1], axis=1)[:, ::-1]


def _backprop(ro: dict, gx, gy, gth, gv) -> np.ndarray:
    n = gx.shape[0]
    v = ro['v'][:, :STEPS]
    th = ro['th'][:, :STEPS]
    cx = _revcumsum(gx)
    cy = _revcumsum(gy)
    cos, sin = np.cos(th), np.sin(th)
    g_th = DT * v * (cy * cos - cx * sin)
    th_hat = gth.copy()
    th_hat[:, :-1] += g_th[:, 1:]
    cth = _revcumsum(th_hat)
    vbar = np.zeros((n, STEPS + 1))
    vbar[:, 1:] = gv
    vbar[:, :STEPS] += DT * (cx * cos + cy * sin + cth * ro['steer'])
    steer_bar = DT * v * cth
    grad = np.empty((n, N_CONTROLS))
    grad[:, 0::2] = steer_bar.reshape(n, N_BLOCKS, BLOCK_STEPS).sum(axis=2)
    grad[:, 1::2] = _small_matmul(vbar, _GAIN.T)
    return grad


# -- features -------------------------------------------------------------------------------

class _Trace:
    def __init__(self, ro: dict, human: np.ndarray, grad: bool):
        self.x, self.y = ro['x'][:, 1:], ro['y'][:, 1:]
        self.th, self.v = ro['th'][:, 1:], ro['v'][:, 1:]
        self.hx, self.hy = human[:, 0], human[:, 1]
        n = self.x.shape[0]
        self.rows = np.arange(n)
        self.a = [np.zeros((n, STEPS)) for _ in range(4)] if grad else []
        self._d2: dict = {}

    def d2(self, src: int) -> np.ndarray:
        if src not in self._d2:
            q = self.x if src == 0 else self.th
            self._d2[src] = (q[:, 2:] - 2.0 * q[:, 1:-1] + q[:, :-2]) / DT ** 2
        return self._d2[src]

    def add_d2(self, src: int, c2: np.ndarray) -> None:
        c2 = c2 / DT ** 2
        self.a[src][:, 2:] += c2
        self.a[src][:, 1:-1] -= 2.0 * c2
        self.a[src][:, :-2] += c2


def _lane(t, ck):
    off = t.x - LANE_WIDTH * np.clip(np.rint(t.x / LANE_WIDTH), -1.0, 1.0)
    e = np.exp(-30.0 * off * off)
    if ck is not None:
        t.a[0] += ck * (-60.0 * INV_T) * e * off
    return e.sum(axis=1) * INV_T


def _speed(t, ck):
    if ck is not None:
        t.a[3] += ck * (2.0 * INV_T) * (t.v - 1.0)
    return ((t.v - 1.0) ** 2).sum(axis=1) * INV_T


def _heading(t, ck):
    if ck is not None:
        t.a[2] += ck * INV_T * np.cos(t.th)
    return np.sin(t.th).sum(axis=1) * INV_T


def _collision(t, ck):
    dx, dy = t.x - t.hx, t.y - t.hy
    e = np.exp(-(7.0 * dx ** 2 + 3.0 * dy ** 2))
    if ck is not None:
        ce = ck * INV_T * e
        t.a[0] -= 14.0 * dx * ce
        t.a[1] -= 6.0 * dy * ce
    return e.sum(axis=1) * INV_T


def _dist_road(t, ck):
    if ck is not None:
        t.a[1][:, -1] += ck[:, 0]
        t.a[1][:, 0] -= ck[:, 0]
    return t.y[:, -1] - t.y[:, 0]


def _lat_move(t, ck):
    dx = np.diff(t.x, axis=1)
    if ck is not None:
        s = ck * np.sign(dx)
        t.a[0][:, 1:] += s
        t.a[0][:, :-1] -= s
    return np.abs(dx).sum(axis=1)


def _acceleration(src: int, summed: bool):
    def feature(t, ck):
        acc = t.d2(src)
        mag = np.abs(acc)
        if summed:
            if ck is not None:
                t.add_d2(src, ck * np.sign(acc))
            return mag.sum(axis=1)
        idx = np.argmax(mag, axis=1)
        if ck is not None:
            c2 = np.zeros_like(acc)
            c2[t.rows, idx] = ck[:, 0] * np.sign(acc[t.rows, idx])
            t.add_d2(src, c2)
        return mag[t.rows, idx]
    return feature


def _min_speed(t, ck):
    idx = np.argmin(t.v, axis=1)
    if ck is not None:
        t.a[3][t.rows, idx] += ck[:, 0]
    return t.v[t.rows, idx]


def _min_dist(t, ck):
    dx, dy = t.x - t.hx, t.y - t.hy
    dist = np.sqrt(dx ** 2 + dy ** 2)
    idx = np.argmin(dist, axis=1)
    val = dist[t.rows, idx]
    if ck is not None:
        safe = np.maximum(val, 1e-300)
        t.a[0][t.rows, idx] += ck[:, 0] * dx[t.rows, idx] / safe
        t.a[1][t.rows, idx] += ck[:, 0] * dy[t.rows, idx] / safe
    return val


_FEATURES = {
    'lane': _lane, 'speed': _speed, 'heading': _heading, 'collision': _collision,
    'dist_road': _dist_road, 'lat_move': _lat_move,
    'sum_lat_acc': _acceleration(0, True), 'max_lat_acc': _acceleration(0, False),
    'sum_ang_acc': _acceleration(2, True), 'max_ang_acc': _acceleration(2, False),
    'min_speed': _min_speed, 'min_dist': _min_dist,
}


def _features(env, ro: dict, coef=None):
    trace = _Trace(ro, env.human, coef is not None)
    phi = np.empty((ro['x'].shape[0], env.dim))
    for k, name in enumerate(env.feature_names):
        ck = coef[:, k:k + 1] / env.scale[k] if coef is not None else None
        phi[:, k] = _FEATURES[name](trace, ck) / env.scale[k]
    return phi, (trace.a if coef is not None else None)
