"""
The Metropolis-Hastings posterior of the sample-based learners (Entropy, volume, sample-regret).

As in the published implementation: a logistic answer model ``P(A) = σ(w·ψ)`` over difference
rows ``ψ = s·(φ_A − φ_B)``, a uniform prior on the unit ball (intersected with the admissible
cone where a scenario has one), and a chain restarted from 0 at every update (step 0.1, burn-in
1000, thinning 50, M = 100 kept samples). "About the same" answers enter through Davidson's tie
term (``log_tie``). The chain's decisions run in ``mh_compiled``'s numba loop where numba imports,
else in the numpy block walk here (``_Walk``); both give the step-by-step loop's samples bitwise.
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
from typing import Callable, Optional

import numpy as np
from pref_learning_ros.core.mh_compiled import walk_kernel

__all__ = ['log_likelihood', 'log_tie', 'mh_samples', 'MHSettings', 'TIE_NU']


@dataclass(frozen=True)
class MHSettings:
    step: float = 0.1
    burn: int = 1000
    thin: int = 50
    samples: int = 100


TIE_NU = 1.0     # Davidson's tie parameter for "about the same" answers (issue 12)


def log_likelihood(w: np.ndarray, psi_rows: np.ndarray, same_rows: Optional[np.ndarray] = None
                   ) -> np.ndarray:
    """
    ``Σ_k log σ(w·ψ_k)`` for each row of ``w``: the logistic model of the chosen paths.

    ``same_rows`` (``ψ = s·(φ_A − φ_B)`` of "about the same" answers) add Davidson's tie term
    ``log ν − log(2 cosh(w·ψ/2) + ν)``, which peaks where the two utilities are equal.
    """
    out = _log_sigmoid(np.atleast_2d(w) @ np.atleast_2d(psi_rows).T).sum(axis=1)
    if same_rows is not None and np.size(same_rows):
        out = out + log_tie(np.atleast_2d(w) @ np.atleast_2d(same_rows).T).sum(axis=1)
    return out


def log_tie(z: np.ndarray, nu: float = TIE_NU) -> np.ndarray:
    """``log(ν / (2 cosh(z/2) + ν))`` without overflow: Davidson's P(same) at ``z = w·ψ``."""
    h = 0.5 * np.abs(z)
    return np.log(nu) - h - np.log1p(np.exp(-2.0 * h) + nu * np.exp(-h))


def mh_samples(psi_rows: np.ndarray, dim: int, rng: np.random.Generator,
               cone: Optional[np.ndarray] = None, settings: MHSettings = MHSettings(),
               same_rows: Optional[np.ndarray] = None) -> np.ndarray:
    """
    Draw M posterior samples by random-walk Metropolis–Hastings from ``x0 = 0``.

    The target is the logistic likelihood of the answers (rows ``ψ = s·(φ_pref − φ_other)``)
    times a uniform prior on the unit ball (and on ``{w : G w ≥ 0}`` if ``cone`` is given).
    Kept states are chain indices ``burn + thin − 1, burn + 2·thin − 1, …``; a rejected
    proposal repeats the current state, as in the published sampler. ``same_rows`` add the
    tie term of "about the same" answers (``log_likelihood``).
    """
    psi = np.asarray(psi_rows, dtype=float).reshape(-1, dim)
    same = None if same_rows is None else np.asarray(same_rows, dtype=float).reshape(-1, dim)
    if same is not None and same.size:            # "about the same" answers: the tie term too
        return _chain(lambda w: float(log_likelihood(w, psi, same)[0]),
                      float(log_likelihood(np.zeros(dim), psi, same)[0]), dim, rng, cone,
                      settings, psi, same)
    return _chain(lambda w: float(_log_sigmoid(psi @ w).sum()) if psi.size else 0.0,
                  float(log_likelihood(np.zeros(dim), psi)[0]) if psi.size else 0.0,
                  dim, rng, cone, settings, psi, np.empty((0, dim)))


def _log_sigmoid(z: np.ndarray) -> np.ndarray:
    """``log σ(z)`` without overflow, from the fast exp/log1p kernels (not logaddexp)."""
    return np.minimum(z, 0.0) - np.log1p(np.exp(-np.abs(z)))


def _chain(log_target: Callable[[np.ndarray], float], lx: float, dim: int,
           rng: np.random.Generator, cone: Optional[np.ndarray], settings: MHSettings,
           psi: np.ndarray, same: np.ndarray) -> np.ndarray:
    """
    Run the random-walk chain from ``x0 = 0`` (log target ``lx`` there); keep M states.

    The chain is the one step-by-step loop of ``y = x + step_t``, accept if ``|y|² ≤ 1``, in
    the cone and ``log u_t < log p(y) − log p(x)``, run by the compiled kernel
    (``_compiled_accepted``) or ``_TREE_DEPTH`` steps at a time (``_Walk``), each deciding in
    doubt by the loop's own test (``_Exact``). The states are re-added exactly as that loop adds
    them, so the samples are bitwise those of the loop for the same ``rng``.
    """
    n_steps = settings.burn + settings.thin * settings.samples
    steps = rng.normal(scale=settings.step, size=(n_steps, dim))
    log_u = np.log(rng.random(n_steps))
    kernel = walk_kernel()
    if kernel is not None:            # numba: one compiled loop, doubtful steps by _Exact
        acc = _compiled_accepted(kernel, _Exact(log_target, lx, steps, log_u, cone), psi, same)
    else:
        walk = _Walk(log_target, lx, steps, log_u, cone, psi, same)
        t = 0
        while t < n_steps:
            k = min(_TREE_DEPTH, n_steps - t)
            walk.block(t, k)
            t += k
        acc = np.asarray(walk.accepted, dtype=np.intp)
    # state after m acceptances: 0 + s_a1 + … + s_am, added left to right as the loop adds them
    states = np.add.accumulate(np.vstack((np.zeros((1, dim)), steps[acc])), axis=0)
    at = np.arange(settings.burn, n_steps)
    at = at[(at - settings.burn + 1) % max(settings.thin, 1) == 0]
    kept = np.empty((settings.samples, dim))
    kept[:at.size] = states[np.searchsorted(acc, at, side='right')]
    return kept


_TREE_DEPTH = 7        # chain steps decided per vectorised block (2^7 − 1 candidate states)
_MARGIN = 1e-9         # a decision this close to its threshold is re-run exactly
_SYNC = 16             # blocks between re-derivations of the state from the exact sum


def _tolerance(psi: np.ndarray, same: np.ndarray) -> float:
    """Return a bound far above the log target's rounding error at any state in the ball."""
    # |w·ψ| <= |ψ|_1 there, and every term is 1-Lipschitz in w·ψ
    return _MARGIN * (8.0 + 4.0 * (np.abs(psi).sum() + np.abs(same).sum())
                      + 4.0 * (len(psi) + len(same)))


def _scaled_cone_rows(g: Optional[np.ndarray], dim: int) -> np.ndarray:
    """Return the cone's nonzero rows scaled to unit 1-norm (a zero row passes every y exactly)."""
    g = np.empty((0, dim)) if g is None else g[np.any(g != 0.0, axis=1)]
    return g / np.abs(g).sum(axis=1, keepdims=True)


@functools.lru_cache(maxsize=None)
def _tree(k: int) -> np.ndarray:
    """
    Return the ``(k, 2^k − 1)`` 0/1 matrix of every proposal the next ``k`` steps can make.

    Column ``2^j − 1 + s`` is the proposal of step ``j`` from the state reached by the decisions
    ``s`` (bit ``i`` set: step ``i`` accepted): that state is reached again, once step ``j`` is
    accepted, as ``s + 2^j``, so the log target of state ``s > 0`` sits in column ``s − 1``.
    """
    rows = np.zeros((k, (1 << k) - 1))
    for j in range(k):
        for s in range(1 << j):
            r = (1 << j) - 1 + s
            rows[:j, r] = [(s >> i) & 1 for i in range(j)]
            rows[j, r] = 1.0
    return rows


@functools.lru_cache(maxsize=None)
def _tree_and_state(k: int) -> np.ndarray:
    """``_tree(k)`` with a row of ones below: ``[P | x] @ this`` is ``x + P @ _tree(k)``."""
    return np.vstack((_tree(k), np.ones((1, (1 << k) - 1))))


class _Exact:
    """
    The step-by-step loop's own decisions, for the steps a fast walk leaves in doubt.

    It holds the exact state ``x`` (the loop's left-to-right sum of the accepted steps, brought
    up to date by ``sync``), the loop's log target there (``lx``; None: not computed since the
    last acceptance) and the accepted step indices, which the fast walk appends to.
    """

    def __init__(self, log_target: Callable[[np.ndarray], float], lx0: float,
                 steps: np.ndarray, log_u: np.ndarray, cone: Optional[np.ndarray]) -> None:
        self.log_target, self.lx0 = log_target, lx0
        self.steps, self.log_u = steps, log_u
        self.g = None if cone is None else np.atleast_2d(cone)
        self.lx: Optional[float] = lx0
        self.x, self.synced = np.zeros(steps.shape[1]), 0
        self.accepted: list[int] = []

    def sync(self) -> np.ndarray:
        """Bring the exact state up to date: the loop's additions, left to right."""
        if len(self.accepted) > self.synced:
            rows = self.steps[self.accepted[self.synced:]]
            self.x = np.add.accumulate(np.vstack((self.x[None], rows)), axis=0)[-1]
            self.synced = len(self.accepted)
        return self.x

    def exact(self, t: int) -> bool:
        """Decide step ``t`` as the step-by-step loop does (the same operations on the same x)."""
        x = self.sync()
        y = x + self.steps[t]
        g = self.g
        if y @ y <= 1.0 and (g is None or np.all(g @ y >= 0.0)):
            ly = self.log_target(y)
            if self.lx is None:           # the loop's value at x: x's own evaluation, repeated
                self.lx = self.log_target(x) if self.accepted else self.lx0
            if self.log_u[t] < ly - self.lx:
                self.lx = ly
                self.accepted.append(t)
                return True
        return False


def _compiled_accepted(kernel: Callable, chain: _Exact, psi: np.ndarray, same: np.ndarray
                       ) -> np.ndarray:
    """
    Return the accepted step indices: ``kernel`` (``mh_compiled``) decides, ``chain`` doubts.

    The kernel runs from the exact state until a step is in doubt; ``chain.exact`` decides it,
    and the kernel resumes after it from the exact state (and the exact log target, if known).
    """
    steps, log_u = chain.steps, chain.log_u
    n_steps, dim = steps.shape
    g = np.ascontiguousarray(_scaled_cone_rows(chain.g, dim))
    psi, same = np.ascontiguousarray(psi), np.ascontiguousarray(same)
    tol = _tolerance(psi, same)
    acc = np.empty(n_steps, dtype=np.intp)
    x, fx, n_acc, t = np.zeros(dim), chain.lx0, 0, 0
    while True:
        t, n_new, fx = kernel(steps, log_u, psi, same, g, x, fx, t, acc, n_acc, tol, _MARGIN,
                              TIE_NU)
        if n_new > n_acc:
            chain.accepted += acc[n_acc:n_new].tolist()
            chain.lx, n_acc = None, n_new
        if t >= n_steps:
            return acc[:n_acc]
        if chain.exact(t):
            acc[n_acc], n_acc = t, n_acc + 1
        x[:] = chain.sync()
        fx = fx if chain.lx is None else chain.lx
        t += 1


class _Walk(_Exact):
    """
    The chain between blocks: its state, the log target there and the accepted step indices.

    A block of ``k`` steps evaluates, vectorised and to within rounding, ``|y|²``, the log
    target and the cone margins of all ``2^k − 1`` proposals those steps can make (``_tree``),
    from the projections ``[ψ·y, −ψ·y, Σψ·y, ties, cone, y]`` of every step drawn at once,
    then follows the decisions actually taken. A decision within ``_MARGIN`` of its threshold
    (far beyond the rounding of either evaluation), or on non-finite input, is taken by
    ``exact``: the step-by-step loop's own test on the exact state, so every decision is the
    loop's. The approximate state is re-derived from the exact one every ``_SYNC`` blocks.
    """

    def __init__(self, log_target: Callable[[np.ndarray], float], lx0: float,
                 steps: np.ndarray, log_u: np.ndarray, cone: Optional[np.ndarray],
                 psi: np.ndarray, same: np.ndarray) -> None:
        super().__init__(log_target, lx0, steps, log_u.tolist(), cone)
        dim = steps.shape[1]
        g = _scaled_cone_rows(self.g, dim)
        n, ns, nc = len(psi), len(same), len(g)
        self.cols = (n, 2 * n, 2 * n + 1, 2 * n + 1 + ns, 2 * n + 1 + ns + nc)
        self.w = np.hstack((psi.T, -psi.T, psi.sum(axis=0)[:, None], same.T,
                            g.T, np.eye(dim)))
        self.proj = np.ascontiguousarray((steps @ self.w).T)
        self.coef = np.concatenate((np.full(n, 0.5), np.full(n, -1.0), [0.5]))
        self.aug = {j: np.empty((self.w.shape[1], j + 1)) for j in range(1, _TREE_DEPTH + 1)}
        self.ones_d = np.ones(dim)
        self.tie = np.ones(ns)
        self.base = np.zeros(self.w.shape[1])      # projections of the state (approximate)
        self.fx = lx0                    # log target at the state, to within rounding
        self.blocks = 0
        self.tol = _tolerance(psi, same)

    def approx(self, t0: int, k: int) -> tuple:
        """Return the projections, ``|y|²``, log target and least cone margin of each row."""
        a = self.aug[k]                     # [steps t0 … t0 + k − 1 | state]: one product
        a[:, :k] = self.proj[:, t0:t0 + k]
        a[:, k] = self.base
        zz = a @ _tree_and_state(k)                                   # one column per row
        n, n2, n3, n4, n5 = self.cols
        buf = np.empty((n2 + 1, zz.shape[1]))
        np.minimum(zz[:n], zz[n:n2], out=buf[:n])          # −|ψ·y|
        np.exp(buf[:n], out=buf[n:n2])
        np.log1p(buf[n:n2], out=buf[n:n2])
        buf[n2] = zz[n2]
        f = self.coef @ buf       # Σ log σ(z): Σ −|z|/2 − log1p(exp(−|z|)) + Σz/2
        if n4 > n3:
            f += self.tie @ log_tie(zz[n3:n4])
        c = memoryview(zz[n4:n5].min(axis=0)) if n5 > n4 else None
        return zz, memoryview(self.ones_d @ np.square(zz[n5:])), memoryview(f), c

    def block(self, t0: int, k: int) -> None:
        """Take the decisions of steps ``t0 … t0 + k − 1``."""
        zz, nrm, f, c = self.approx(t0, k)
        lo, hi, tol, log_u = 1.0 - _MARGIN, 1.0 + _MARGIN, self.tol, self.log_u
        s, fx, last = 0, self.fx, -1
        for j in range(k):
            r = (1 << j) - 1 + s          # the proposal of step j from the current state
            if nrm[r] > hi:
                continue                  # outside the ball: rejected
            verdict = None
            if nrm[r] <= lo:
                cr = c[r] if c is not None else 1.0
                if cr < -_MARGIN:
                    verdict = False       # outside the cone
                elif cr > _MARGIN:
                    m = f[r] - fx - log_u[t0 + j]
                    verdict = True if m > tol else False if m < -tol else None
            if verdict is None:
                verdict = self.exact(t0 + j)
            elif verdict:
                self.lx = None
                self.accepted.append(t0 + j)
            if verdict:
                s += 1 << j
                fx, last = f[r], r
        self.fx = fx
        self.blocks += 1
        if self.blocks % _SYNC == 0:
            self.sync()
        elif last >= 0:
            self.base = zz[:, last]

    def sync(self) -> np.ndarray:
        """Bring the exact state up to date (the loop's additions) and re-project it."""
        x = super().sync()
        self.base = x @ self.w
        return x
