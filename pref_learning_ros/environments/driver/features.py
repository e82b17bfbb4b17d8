"""
The Driver features: their names, normalisation, and values with adjoints for the gradient.

Every feature is a function of the robot's recorded post-step states t = 1..50 (and the human
car's), divided by its std over uniform random controls. The divisor rule is the one behind the
EAL constants of the first four features (the std of the raw feature over random controls);
it is used for every new feature too. Each feature function returns its raw value (N,) and, when
given the coefficient ``ck`` (N, 1) of that feature in a linear combination (or one float for
all rows), adds the adjoint of ``ck · value`` with respect to the recorded states, which
``dynamics.backprop`` turns into the gradient with respect to the controls. Min, max and
absolute value features are not smooth: their gradient is the subgradient at the attained index
(the argmin/argmax time step, the attained lane, ``sign(0) = 0``), which is the true gradient
almost everywhere.
"""

from __future__ import annotations

from typing import Callable, Optional, Sequence, Union

import numpy as np
from pref_learning_ros.environments.driver.dynamics import DT, LANE_WIDTH, Rollout, STEPS

__all__ = ['ALL_FEATURES', 'DRIVER_FEATURES', 'EXTENDED_FEATURES', 'feature_set',
           'FEATURE_DOCS', 'features_and_adjoints', 'NORMALISATION']

# Divisors of every feature: the std of the raw feature over uniform random controls. The
# first four are the EAL constants (they must stay exactly these, the fixture depends on them);
# the others were measured by ``scripts/driver_normalisation.py`` (1,000,000 random control
# vectors, seed 0).
NORMALISATION = {
    'lane': 0.15343634,
    'speed': 0.42202643,
    'heading': 0.06112367,
    'collision': 0.15258019,
    'dist_road': 1.01096974,
    'lat_move': 0.28526601,
    'sum_lat_acc': 3.59852054,
    'max_lat_acc': 0.22658997,
    'sum_ang_acc': 6.91178223,
    'max_ang_acc': 2.60581177,
    'min_speed': 0.24853232,
    'min_dist': 0.08046262,
}

FEATURE_DOCS = {
    'lane': 'mean exp(-30 min_c (x - c)^2) over the three lane centres c',
    'speed': 'mean (v - 1)^2 (higher is worse)',
    'heading': 'mean sin(theta)',
    'collision': 'mean exp(-(7 dx^2 + 3 dy^2)) to the human car',
    'dist_road': 'y_50 - y_1, distance travelled along the road',
    'lat_move': 'sum_t |x_{t+1} - x_t|, summed lateral movement',
    'sum_lat_acc': 'sum_t |x_{t+1} - 2 x_t + x_{t-1}| / dt^2',
    'max_lat_acc': 'max_t |x_{t+1} - 2 x_t + x_{t-1}| / dt^2',
    'sum_ang_acc': 'sum_t |theta_{t+1} - 2 theta_t + theta_{t-1}| / dt^2',
    'max_ang_acc': 'max_t |theta_{t+1} - 2 theta_t + theta_{t-1}| / dt^2',
    'min_speed': 'min_t v_t',
    'min_dist': 'min_t distance to the human car',
}

DRIVER_FEATURES = ('lane', 'speed', 'heading', 'collision')
EXTENDED_FEATURES = {
    10: DRIVER_FEATURES + ('dist_road', 'lat_move', 'sum_lat_acc', 'max_ang_acc', 'min_speed',
                           'min_dist'),
    12: DRIVER_FEATURES + ('dist_road', 'lat_move', 'sum_lat_acc', 'max_lat_acc',
                           'sum_ang_acc', 'max_ang_acc', 'min_speed', 'min_dist'),
}
ALL_FEATURES = tuple(NORMALISATION)
INV_T = 1.0 / STEPS


def feature_set(name: str) -> tuple[str, ...]:
    """Named feature lists: ``driver`` (d = 4), ``extended`` / ``extended-10``, ``extended-12``."""
    sets = {'driver': DRIVER_FEATURES, 'extended': EXTENDED_FEATURES[10],
            'extended-10': EXTENDED_FEATURES[10], 'extended-12': EXTENDED_FEATURES[12]}
    if name not in sets:
        raise ValueError(f'unknown Driver feature set {name!r}; known: {sorted(sets)}')
    return sets[name]


class _Trace:
    """
    The recorded states of a batch, the human car's, and the adjoints being accumulated.

    ``values`` False: the caller wants only the adjoints, so a feature may skip the work that
    only its value needs (and return None).
    """

    def __init__(self, ro: Rollout, human: np.ndarray, grad: bool, values: bool = True):
        self.x, self.y, self.th, self.v = ro.x[:, 1:], ro.y[:, 1:], ro.th[:, 1:], ro.v[:, 1:]
        self.cos, self.sin = ro.cos[:, 1:], ro.sin[:, 1:]
        self.hx, self.hy = human[:, 0], human[:, 1]
        self.values = values
        n = self.x.shape[0]
        # adjoints of the recorded x, y, heading, speed, each (N, 50)
        self.a = [np.zeros((n, STEPS)) for _ in range(4)] if grad else []
        self._d2: dict[int, np.ndarray] = {}
        self._rows: Optional[np.ndarray] = None
        self._offsets: Optional[tuple[np.ndarray, ...]] = None

    @property
    def rows(self) -> np.ndarray:
        """Return ``arange(N)``, for picking one time step per row."""
        if self._rows is None:
            self._rows = np.arange(self.x.shape[0])
        return self._rows

    def offsets(self) -> tuple[np.ndarray, ...]:
        """Return ``dx, dy, dx², dy²``: the robot's offsets from the human car."""
        if self._offsets is None:
            dx, dy = self.x - self.hx, self.y - self.hy
            self._offsets = dx, dy, dx ** 2, dy ** 2
        return self._offsets

    def d2(self, src: int) -> np.ndarray:
        """Second differences over time of x (``src`` 0) or the heading (2), divided by dt²."""
        if src not in self._d2:
            q = self.x if src == 0 else self.th
            self._d2[src] = (q[:, 2:] - 2.0 * q[:, 1:-1] + q[:, :-2]) / DT ** 2
        return self._d2[src]

    def add_d2(self, src: int, c2: np.ndarray) -> None:
        """Add the adjoint of a (N, 48) weighting of second differences."""
        c2 = c2 / DT ** 2
        self.a[src][:, 2:] += c2
        self.a[src][:, 1:-1] -= 2.0 * c2
        self.a[src][:, :-2] += c2


# A feature's coefficient: None (values only), a float (one weight for every row) or (N, 1).
Ck = Optional[Union[float, np.ndarray]]
_SUM = np.add.reduce                    # ndarray.sum(axis=...), without the Python wrapper


def _col(ck: Union[float, np.ndarray]) -> Union[float, np.ndarray]:
    """Return a coefficient per row, (N,), or the shared float."""
    return ck if isinstance(ck, float) else ck[:, 0]


def _lane(t: _Trace, ck: Ck) -> Optional[np.ndarray]:
    # offset to the nearest lane centre (the attained one of the min over lanes)
    off = t.x - LANE_WIDTH * np.minimum(np.maximum(np.rint(t.x / LANE_WIDTH), -1.0), 1.0)
    e = np.exp(-30.0 * off * off)
    if ck is not None:
        t.a[0] += ck * (-60.0 * INV_T) * e * off
    return _SUM(e, axis=1) * INV_T if t.values else None


def _speed(t: _Trace, ck: Ck) -> Optional[np.ndarray]:
    dv = t.v - 1.0
    if ck is not None:
        t.a[3] += ck * (2.0 * INV_T) * dv
    return _SUM(dv ** 2, axis=1) * INV_T if t.values else None


def _heading(t: _Trace, ck: Ck) -> Optional[np.ndarray]:
    if ck is not None:
        t.a[2] += ck * INV_T * t.cos
    return _SUM(t.sin, axis=1) * INV_T if t.values else None


def _collision(t: _Trace, ck: Ck) -> Optional[np.ndarray]:
    dx, dy, dx2, dy2 = t.offsets()
    e = np.exp(-(7.0 * dx2 + 3.0 * dy2))
    if ck is not None:
        ce = ck * INV_T * e
        t.a[0] -= 14.0 * dx * ce
        t.a[1] -= 6.0 * dy * ce
    return _SUM(e, axis=1) * INV_T if t.values else None


def _dist_road(t: _Trace, ck: Ck) -> np.ndarray:
    if ck is not None:
        t.a[1][:, -1] += _col(ck)
        t.a[1][:, 0] -= _col(ck)
    return t.y[:, -1] - t.y[:, 0]


def _lat_move(t: _Trace, ck: Ck) -> Optional[np.ndarray]:
    dx = np.subtract(t.x[:, 1:], t.x[:, :-1])             # np.diff, unwrapped
    if ck is not None:
        s = ck * np.sign(dx)
        t.a[0][:, 1:] += s
        t.a[0][:, :-1] -= s
    return _SUM(np.abs(dx), axis=1) if t.values else None


def _acceleration(src: int, summed: bool) -> Callable[[_Trace, Ck], Optional[np.ndarray]]:
    """Make the summed or maximum |second difference| of x (``src`` 0) or heading (2) / dt²."""
    def feature(t: _Trace, ck: Ck) -> Optional[np.ndarray]:
        acc = t.d2(src)
        if summed:
            if ck is not None:
                t.add_d2(src, ck * np.sign(acc))
            return _SUM(np.abs(acc), axis=1) if t.values else None
        mag = np.abs(acc)
        idx = np.argmax(mag, axis=1)
        if ck is not None:
            c2 = np.zeros_like(acc)
            c2[t.rows, idx] = _col(ck) * np.sign(acc[t.rows, idx])
            t.add_d2(src, c2)
        return mag[t.rows, idx]
    return feature


def _min_speed(t: _Trace, ck: Ck) -> np.ndarray:
    idx = np.argmin(t.v, axis=1)
    if ck is not None:
        t.a[3][t.rows, idx] += _col(ck)
    return t.v[t.rows, idx]


def _min_dist(t: _Trace, ck: Ck) -> np.ndarray:
    dx, dy, dx2, dy2 = t.offsets()
    dist = np.sqrt(dx2 + dy2)
    idx = np.argmin(dist, axis=1)
    val = dist[t.rows, idx]
    if ck is not None:
        safe = np.maximum(val, 1e-300)
        t.a[0][t.rows, idx] += _col(ck) * dx[t.rows, idx] / safe
        t.a[1][t.rows, idx] += _col(ck) * dy[t.rows, idx] / safe
    return val


_FEATURES: dict[str, Callable[[_Trace, Ck], Optional[np.ndarray]]] = {
    'lane': _lane, 'speed': _speed, 'heading': _heading, 'collision': _collision,
    'dist_road': _dist_road, 'lat_move': _lat_move,
    'sum_lat_acc': _acceleration(0, True), 'max_lat_acc': _acceleration(0, False),
    'sum_ang_acc': _acceleration(2, True), 'max_ang_acc': _acceleration(2, False),
    'min_speed': _min_speed, 'min_dist': _min_dist,
}
assert set(_FEATURES) == set(NORMALISATION)


def features_and_adjoints(names: Sequence[str], scale: np.ndarray, ro: Rollout,
                          human: np.ndarray, coef: Optional[np.ndarray] = None,
                          values: bool = True
                          ) -> tuple[Optional[np.ndarray], Optional[list[np.ndarray]]]:
    """
    Return the features (N, d); with ``coef`` also the adjoints of ``Σ_k coef_k φ_k``.

    ``ro`` is the robot's simulated batch, ``human`` the human car's recorded states (50, 4),
    ``scale`` the divisor of each named feature; ``coef`` is (N, d), one row per control
    vector, or (d,) for all rows alike. The adjoints are with respect to the recorded states
    t = 1..50: a list ``[gx, gy, gth, gv]`` of (N, 50). ``values`` False (with ``coef``)
    returns None for the features and skips what only they need.
    """
    grad = coef is not None
    trace = _Trace(ro, human, grad, values or not grad)
    if not grad:
        cks: list = [None] * len(names)
    elif coef.ndim == 1:                 # one weight vector: each coefficient is one float
        cks = (coef / scale).tolist()    # the (N, 1) columns' division, once per feature
    else:
        cks = [coef[:, k:k + 1] / scale[k] for k in range(len(names))]
    if not trace.values:
        for name, ck in zip(names, cks):
            _FEATURES[name](trace, ck)
        return None, trace.a
    raw = np.empty((ro.x.shape[0], len(names)))
    for k, name in enumerate(names):
        raw[:, k] = _FEATURES[name](trace, cks[k])
    return np.divide(raw, scale, out=raw), (trace.a if grad else None)
