"""
The MH sampler as it was before the blocked walk (commit 740ab76), frozen as the yardstick.

``test_mh_bitwise.py`` checks that ``core.mh.mh_samples`` returns these samples bit for bit,
and ``benchmarks/bench_core.py`` times the two side by side. Do not optimise this file.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from pref_learning_ros.core.mh import log_likelihood, MHSettings


def mh_samples(psi_rows: np.ndarray, dim: int, rng: np.random.Generator,
               cone: Optional[np.ndarray] = None, settings: MHSettings = MHSettings(),
               same_rows: Optional[np.ndarray] = None) -> np.ndarray:
    """Draw M posterior samples by random-walk MH from 0, one step at a time (740ab76)."""
    psi = np.asarray(psi_rows, dtype=float).reshape(-1, dim)
    same = None if same_rows is None else np.asarray(same_rows, dtype=float).reshape(-1, dim)
    if same is not None and same.size:
        return _chain(lambda w: float(log_likelihood(w, psi, same)[0]),
                      float(log_likelihood(np.zeros(dim), psi, same)[0]), dim, rng, cone,
                      settings)
    return _chain(lambda w: float(_log_sigmoid(psi @ w).sum()) if psi.size else 0.0,
                  float(log_likelihood(np.zeros(dim), psi)[0]) if psi.size else 0.0,
                  dim, rng, cone, settings)


def _log_sigmoid(z: np.ndarray) -> np.ndarray:
    return np.minimum(z, 0.0) - np.log1p(np.exp(-np.abs(z)))


def _chain(log_target, lx: float, dim: int, rng: np.random.Generator,
           cone: Optional[np.ndarray], settings: MHSettings) -> np.ndarray:
    n_steps = settings.burn + settings.thin * settings.samples
    steps = rng.normal(scale=settings.step, size=(n_steps, dim))
    log_u = np.log(rng.random(n_steps))
    x = np.zeros(dim)
    kept = np.empty((settings.samples, dim))
    g = None if cone is None else np.atleast_2d(cone)
    k = 0
    for t in range(n_steps):
        y = x + steps[t]
        if y @ y <= 1.0 and (g is None or np.all(g @ y >= 0.0)):
            ly = log_target(y)
            if log_u[t] < ly - lx:
                x, lx = y, ly
        if t >= settings.burn and (t - settings.burn + 1) % settings.thin == 0:
            kept[k] = x
            k += 1
    return kept
