"""
The MH chain's decisions compiled with numba: one machine-code loop over the 6,000 proposals.

``core.mh`` uses this when numba imports (``walk_kernel()`` is not None) and the numpy block
walk otherwise, or when ``PREF_LEARNING_ROS_JIT=0``. Either way every decision is the
step-by-step loop's: the kernel evaluates ``|y|²``, the cone margins and the log target of each
proposal in its own rounding and stops at the first decision within the margin of its
threshold (or on non-finite values); ``core.mh`` takes that one by the loop's own test on the
loop's exact state (``_Exact``) and resumes the kernel after it. So the samples are bitwise
those of the loop for the same generator.
"""

from __future__ import annotations

import functools
import logging
import math
import os
from typing import Callable, Optional

import numpy as np

__all__ = ['walk_kernel']

log = logging.getLogger(__name__)


def _walk(steps, log_u, psi, same, g, x, fx, t, acc, n_acc, tol, margin, nu):
    """
    Decide steps ``t, t + 1, …`` from state ``x`` (log target ``fx``) until one is in doubt.

    Accepted step indices go to ``acc[n_acc:]``; ``x`` is updated in place. Returns the index of
    the step in doubt (``len(steps)`` when none was), the new ``n_acc`` and ``fx``.
    """
    n_steps, dim = steps.shape
    y = np.empty(dim)
    lo, hi, log_nu = 1.0 - margin, 1.0 + margin, math.log(nu)
    while t < n_steps:
        nrm = 0.0
        for i in range(dim):
            y[i] = x[i] + steps[t, i]
            nrm += y[i] * y[i]
        if nrm > hi:                          # outside the ball: rejected
            t += 1
            continue
        if not nrm <= lo:
            return t, n_acc, fx
        c = 1.0
        for r in range(g.shape[0]):           # cone rows, scaled to unit 1-norm
            v = 0.0
            for i in range(dim):
                v += g[r, i] * y[i]
            c = min(c, v)
        if c < -margin:                       # outside the cone: rejected
            t += 1
            continue
        if not c > margin:
            return t, n_acc, fx
        f = 0.0
        for k in range(psi.shape[0]):         # log σ(ψ·y)
            z = 0.0
            for i in range(dim):
                z += psi[k, i] * y[i]
            f += min(z, 0.0) - math.log1p(math.exp(-abs(z)))
        for k in range(same.shape[0]):        # Davidson's tie term
            z = 0.0
            for i in range(dim):
                z += same[k, i] * y[i]
            h = 0.5 * abs(z)
            f += log_nu - h - math.log1p(math.exp(-2.0 * h) + nu * math.exp(-h))
        m = f - fx - log_u[t]
        if m > tol:                           # accepted
            for i in range(dim):
                x[i] = y[i]
            fx = f
            acc[n_acc] = t
            n_acc += 1
        elif not m < -tol:
            return t, n_acc, fx
        t += 1
    return t, n_acc, fx


@functools.lru_cache(maxsize=None)
def walk_kernel() -> Optional[Callable]:
    """
    Return the compiled ``_walk``, or None without numba (or with ``PREF_LEARNING_ROS_JIT=0``).

    Compiled here, once per process, on a two-step chain: numba keeps the machine code in
    ``__pycache__`` (or its user-wide cache where that is read-only), or, where it can write
    neither, compiles without a disk cache. If compiling fails the numpy walk is used.
    """
    if os.environ.get('PREF_LEARNING_ROS_JIT', '1') == '0':
        return None
    try:
        import numba
    except ImportError:
        return None
    for cache in (True, False):
        kernel = numba.njit(cache=cache, nogil=True)(_walk)
        try:
            kernel(np.zeros((2, 1)), np.zeros(2), np.zeros((1, 1)), np.zeros((1, 1)),
                   np.zeros((1, 1)), np.zeros(1), 0.0, 0, np.zeros(2, np.intp), 0, 1e-9, 1e-9,
                   1.0)
            return kernel
        except Exception as exc:      # noqa: B902 - any numba failure: next option
            log.warning('numba could not compile the MH walk (cache=%s): %s', cache, exc)
    return None
