"""
Several bounded L-BFGS-B problems run in lock step, each exactly as ``scipy.optimize.minimize``.

Polishing a Driver trajectory is one small L-BFGS-B problem per start, and one objective call
on one control vector costs about what a call on ten does (it is numpy's per-call overhead).
``minimize_all`` therefore drives scipy's own L-BFGS-B routine (``_lbfgsb.setulb``) for every
problem in turn and evaluates the points that all of them ask for in one batched call. Each
problem sees the same sequence of routine calls, points, values and gradients as under
``minimize(fun, x0, jac=True, method='L-BFGS-B', bounds=..., options=...)``: the start is clipped
into the bounds and evaluated first, a point equal to the last one evaluated is not evaluated
again (``ScalarFunction``'s memo), and ``maxiter`` and ``maxfun`` stop it at the same step. So
the returned points are bit for bit those of ``minimize``, provided the batched objective
returns for each row what it returns for that row alone.

The loop mirrors ``scipy.optimize._lbfgsb_py._minimize_lbfgsb`` of scipy 1.15-1.17 (the C
``setulb`` with ``ln_task``); with another scipy, or without that routine, ``minimize_all``
calls ``minimize`` once per problem instead (the same answers, one row per call).
"""

from __future__ import annotations

from typing import Callable, Optional, Sequence

import numpy as np
import scipy
from scipy.optimize import minimize

try:
    from scipy.optimize import _lbfgsb
except ImportError:                               # pragma: no cover - scipy's private module
    _lbfgsb = None

__all__ = ['LOCKSTEP', 'minimize_all']

_VERSION = tuple(int(p) for p in scipy.__version__.split('.')[:2] if p.isdigit())
LOCKSTEP = (_lbfgsb is not None and hasattr(_lbfgsb, 'setulb')
            and (1, 15) <= _VERSION < (1, 18))

# evaluate(problems, X) -> (f, g): values (k,) and gradients (k, n) of the listed problems
Evaluate = Callable[[list, np.ndarray], tuple[Sequence[float], np.ndarray]]


class _Problem:
    """One L-BFGS-B problem's state: the arrays scipy's loop hands to ``setulb`` each time."""

    def __init__(self, x0: np.ndarray, n: int, m: int):
        self.x = np.array(x0, dtype=np.float64)
        self.f = np.array(0.0, dtype=np.float64)
        self.g = np.zeros((n,), dtype=np.float64)
        self.wa = np.zeros(2 * m * n + 5 * n + 11 * m * m + 8 * m, np.float64)
        self.iwa = np.zeros(3 * n, dtype=np.int32)
        self.task = np.zeros(2, dtype=np.int32)
        self.ln_task = np.zeros(2, dtype=np.int32)
        self.lsave = np.zeros(4, dtype=np.int32)
        self.isave = np.zeros(44, dtype=np.int32)
        self.dsave = np.zeros(29, dtype=np.float64)
        self.nit = 0
        self.nfev = 0
        self.memo_x: Optional[np.ndarray] = None    # the last point evaluated
        self.memo: tuple = (None, None)             # and its value and gradient
        self.asked = False                          # waiting for an evaluation


def minimize_all(evaluate: Evaluate, fun_one: Callable, starts: Sequence[np.ndarray],
                 lower: float, upper: float, options: dict) -> list[np.ndarray]:
    """
    Return, per start, the ``x`` that ``minimize`` (L-BFGS-B, ``jac=True``) ends at.

    ``evaluate(ids, X)`` returns the values and gradients of problems ``ids`` at the rows of
    ``X``; ``fun_one(i)`` the one-row objective of problem ``i`` for the fallback. Every
    variable has the bounds [``lower``, ``upper``]; ``options`` are ``maxiter``, ``ftol`` and
    ``gtol`` (and optionally ``maxcor``, ``maxls``, ``maxfun``), as for ``minimize``.
    """
    if not LOCKSTEP:
        return [minimize(fun_one(i), np.asarray(s, dtype=float), jac=True, method='L-BFGS-B',
                         bounds=[(lower, upper)] * np.size(s), options=options).x
                for i, s in enumerate(starts)]
    m = int(options.get('maxcor', 10))
    maxls = int(options.get('maxls', 20))
    maxiter = int(options.get('maxiter', 15000))
    maxfun = int(options.get('maxfun', 15000))
    factr = float(options.get('ftol', 2.2204460492503131e-09)) / np.finfo(float).eps
    pgtol = float(options.get('gtol', 1e-5))
    x0 = [np.clip(np.asarray(s, dtype=float).ravel(), lower, upper) for s in starts]
    n = x0[0].shape[0]
    lo, hi = np.full(n, float(lower)), np.full(n, float(upper))
    nbd = np.full(n, 2, dtype=np.int32)                  # both bounds finite
    probs = [_Problem(x, n, m) for x in x0]
    _evaluate(evaluate, probs, list(range(len(probs))), x0)   # ScalarFunction's first call
    waiting = list(range(len(probs)))                    # problems about to call setulb
    while waiting:
        need, at = [], []
        for i in waiting:
            p = probs[i]
            if p.asked:                                  # its point has just been evaluated
                p.f, p.g = p.memo
                p.asked = False
            while True:
                p.g = p.g.astype(np.float64)
                _lbfgsb.setulb(m, p.x, lo, hi, nbd, p.f, p.g, factr, pgtol, p.wa, p.iwa,
                               p.task, p.lsave, p.isave, p.dsave, maxls, p.ln_task)
                if p.task[0] == 3:                       # wants f and g at p.x
                    if np.array_equal(p.x, p.memo_x):
                        p.f, p.g = p.memo
                        continue
                    p.asked = True
                    need.append(i)
                    at.append(p.x.copy())
                    break
                if p.task[0] == 1:                       # a new iterate
                    p.nit += 1
                    if p.nit >= maxiter:
                        p.task[0], p.task[1] = 5, 504
                    elif p.nfev > maxfun:
                        p.task[0], p.task[1] = 5, 502
                    continue
                break                                    # converged, stopped or failed
        if need:
            _evaluate(evaluate, probs, need, at)
        waiting = need
    return [p.x for p in probs]


def _evaluate(evaluate: Evaluate, probs: list, ids: list, at: list) -> None:
    """Evaluate problems ``ids`` at their points ``at`` in one call; remember the results."""
    f, g = evaluate(ids, np.array(at))
    for k, i in enumerate(ids):
        p = probs[i]
        p.memo_x = at[k]
        p.memo = f[k], g[k]
        p.nfev += 1
