"""
Information gain of pool pairs under MH posterior samples: the paper's "Entropy" baseline.

``information_gain`` scores a pool of difference rows ``ψ`` (``P(A) = σ(w·ψ)``) under M posterior
samples; ``best_information_gain`` picks the pair the Entropy learner asks. The selection scores
in float32 only the pairs that a cheap upper bound (``gain_bound``) cannot rule out of the
float32 top ``refine``; it returns exactly what scoring the whole pool returns.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np
from pref_learning_ros.core.blas_threads import single_thread
from pref_learning_ros.core.mh import _log_sigmoid

LN2 = float(np.log(2.0))
CHUNK = 1024         # rows scored at a time (the pruned selection uses the same chunks)
PRUNE_TOL = 1e-3     # bits: the pruning margin, at least 10x the kernel's rounding (prune_margin)


def information_gain(psi_pool: np.ndarray, samples: np.ndarray, chunk: int = CHUNK,
                     dtype=np.float64) -> np.ndarray:
    """
    Score each pool pair by its expected information gain (bits) under the M posterior samples.

    ``IG(q) = (1/M) Σ_m Σ_o p_o^{qm} log2(p_o^{qm} / p̄_o^q)`` with ``p_A = σ(w_m·ψ_q)`` and
    ``p̄_o^q = (1/M) Σ_m p_o^{qm}``. It is evaluated as the equal ``H(p̄) − (1/M) Σ_m H(p_m)``.
    ``H(σ(z))`` is even in ``z``, so with ``e = exp(−|z|)`` and ``q = e/(1 + e) = σ(−|z|)``:
    ``H = log(1 + e) + q·|z|`` and ``p_A = ½ + sign(z)·(½ − q)``: one exp, one log and one
    division per entry (numpy's SIMD kernels; ``log1p`` is not vectorised and costs 10× more),
    no ``0·log 0``, no overflow. ``chunk`` rows are scored at a time in reused buffers that stay
    in the L2 cache, with OpenBLAS on one thread (its second thread only spins on these thin
    products, see ``blas_threads``).
    """
    dtype = np.dtype(dtype)
    w_t = np.ascontiguousarray(np.asarray(samples, dtype=dtype).T)      # (d, M)
    n, m = psi_pool.shape[0], w_t.shape[1]
    out = np.empty(n)
    bufs = [np.empty((min(chunk, n), m), dtype) for _ in range(4)]
    ones = np.ones(m, dtype)
    with single_thread():
        for lo in range(0, n, chunk):
            hi = min(lo + chunk, n)
            out[lo:hi] = _chunk_gains(np.asarray(psi_pool[lo:hi], dtype=dtype), w_t, ones,
                                      *(b[:hi - lo] for b in bufs))
    return out


def _chunk_gains(rows: np.ndarray, w_t: np.ndarray, ones: np.ndarray, z: np.ndarray,
                 na: np.ndarray, e: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Return the gains (bits) of one chunk of rows, in ``information_gain``'s arithmetic."""
    np.matmul(rows, w_t, out=z)                                      # z = w_m·ψ
    return _gain_bits(*_entropy_sums(z, na, e, s, lambda a: a @ ones), z.shape[1])


_SIGN_BIT = {np.dtype(np.float32): (np.int32, np.int32(-2 ** 31)),
             np.dtype(np.float64): (np.int64, np.int64(-2 ** 63))}


def _entropy_sums(z: np.ndarray, na: np.ndarray, e: np.ndarray, s: np.ndarray,
                  row_sums: Callable[[np.ndarray], np.ndarray]
                  ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return ``Σ_m H(p_m)`` and ``Σ_m (p_A − ½)`` of each row of ``z = w_m·ψ``, in float64.

    ``na``, ``e``, ``s`` are work buffers shaped like ``z``, overwritten in place (no allocation
    per chunk); ``−|z|`` and ``sign(z)`` are sign-bit operations. ``row_sums(a)`` returns
    ``a @ ones`` (the BLAS product ``information_gain`` makes on each chunk).
    """
    ity, sign = _SIGN_BIT[z.dtype]
    np.bitwise_or(z.view(ity), sign, out=na.view(ity))               # −|z|
    np.exp(na, out=e)                                                # e = exp(−|z|)
    np.add(e, 1.0, out=s)
    np.divide(e, s, out=e)                                           # q = σ(−|z|)
    np.log(s, out=s)                                                 # log(1 + e)
    h_sum = row_sums(s) - np.einsum('ij,ij->i', e, na)               # Σ log(1 + e) + q|z|
    np.subtract(0.5, e, out=e)                                       # ½ − q …
    np.bitwise_and(z.view(ity), sign, out=na.view(ity))
    np.bitwise_xor(e.view(ity), na.view(ity), out=e.view(ity))       # … signed by z: p_A − ½
    return h_sum.astype(float), row_sums(e).astype(float)


def _gain_bits(h_sum: np.ndarray, dp_sum: np.ndarray, m: int) -> np.ndarray:
    """Return ``H(p̄) − (1/M) Σ_m H(p_m)`` in bits from the two sums of ``_entropy_sums``."""
    return (_answer_entropy(0.5 + dp_sum / m) - h_sum / m) / LN2         # p̄_A = ½ + Σ/M


def _answer_entropy(m1: np.ndarray) -> np.ndarray:
    """Return ``H(p̄)`` (nats) of the mean answer probabilities ``p̄_A``, with ``0·log 0 = 0``."""
    m2 = 1.0 - m1
    with np.errstate(divide='ignore', invalid='ignore'):
        return -(np.where(m1 > 0, m1 * np.log(m1), 0.0)
                 + np.where(m2 > 0, m2 * np.log(m2), 0.0))


def gain_bound(psi_pool: np.ndarray, samples: np.ndarray, chunk: int = 8192) -> np.ndarray:
    """
    Return an upper bound (bits) on each pair's information gain, ``Var_m(w_m·ψ) / (8 ln 2)``.

    ``IG`` is the mutual information of the answer and the sample index, and ``I = min_q E_m
    KL(p_m ‖ q)``. With ``q = σ(c)``, ``KL(σ(z) ‖ σ(c))`` is the Bregman divergence of ``log(1 +
    e^t)``, whose second derivative ``σ'`` is at most ¼, so it is at most ``(z − c)²/8``; ``c``
    the mean of ``z`` gives ``IG ≤ Var_m(z)/8`` nats. ``Var_m(z) = ψᵀCψ`` (C the samples'
    covariance) costs O(d²) a pair and no pass over the samples. The bound covers the z the
    float32 kernel sees: ``√Var`` is inflated by ``(d + 3)·2⁻²⁴·‖ψ‖∞·max_m ‖w_m‖₁``, which bounds
    ``|z₃₂ − z|`` (rounding ψ and w to float32 and a d-term float32 dot), and ``Var`` by
    ``32(2d + M + 4)·2⁻⁵³·d²‖ψ‖∞²·max_m ‖w_m‖²``, 8× the float64 rounding bound of computing C
    and ``ψᵀCψ`` (``|ψ|ᵀ|C||ψ| ≤ d²‖ψ‖∞²·4 max_m ‖w_m‖²``), ``‖ψ‖∞`` over the rows given.
    """
    w = np.asarray(samples, dtype=float)
    m, d = w.shape
    wc = w - w.mean(axis=0)
    cov = (wc.T @ wc) / m
    n = psi_pool.shape[0]
    out = np.empty(n)
    buf = np.empty((min(chunk, n), d))
    ones = np.ones(d)
    psi_max = 0.0
    with single_thread():
        for lo in range(0, n, chunk):
            p = np.asarray(psi_pool[lo:lo + chunk], dtype=float)
            psi_max = max(psi_max, np.max(p, initial=0.0), -np.min(p, initial=0.0))
            q = np.matmul(p, cov, out=buf[:p.shape[0]])
            np.multiply(q, p, out=q)
            out[lo:lo + p.shape[0]] = q @ ones                          # ψᵀCψ
    dz = (d + 3) * 2.0 ** -24 * psi_max * float(np.max(np.abs(w).sum(axis=1)))
    dv = 32 * (2 * d + m + 4) * 2.0 ** -53 * d * d * psi_max ** 2 * float(
        np.max(np.einsum('ij,ij->i', w, w)))
    np.add(out, dv, out=out)
    np.maximum(out, 0.0, out=out)
    np.sqrt(out, out=out)
    np.add(out, dz, out=out)
    return np.square(out, out=out) / (8 * LN2)


def best_information_gain(psi_pool: np.ndarray, samples: np.ndarray, refine: int = 256,
                          prune: bool = True) -> tuple[int, float]:
    """
    Return the pool index with the highest information gain, and that gain (bits).

    The pool is scored in float32 (4× faster than float64, where exp and log are
    SIMD-vectorised); the ``refine`` best are re-scored in float64 and the best of those is
    returned, ties to the lowest index. The float32 error (about 1e-6 bits) is far below the
    gap between the refined candidates and the rest. The re-scoring keeps the earlier
    (log-sigmoid) float64 arithmetic, which is cheap on ``refine`` rows: pairs whose gains tie
    exactly in theory (``ψ`` and ``−ψ`` both in the pool) are then told apart by the same
    rounding as before, so the same pair is chosen and recorded results stay byte-identical.

    ``prune`` (the default) skips the float32 scoring of pairs that cannot be among the
    ``refine`` best (``top_candidates``); the candidates, hence the result, are the same.
    """
    top, _ = top_candidates(psi_pool, samples, refine, prune)
    exact = _information_gain_log_sigmoid(psi_pool[top], samples)
    best = int(np.argmax(exact))
    return int(top[best]), float(exact[best])


def top_candidates(psi_pool: np.ndarray, samples: np.ndarray, refine: int = 256,
                   prune: bool = True) -> tuple[np.ndarray, int]:
    """
    Return the sorted indices of the ``refine`` best pairs by float32 gain, and the count scored.

    Without ``prune``: ``information_gain`` in float32 over the whole pool and the ``refine``
    largest by ``argpartition``. With it, the same set, exactly. Chunks are scored in pool
    order, each pair by bitwise the arithmetic ``information_gain`` gives it (``_pruned_top``),
    skipping every pair whose ``gain_bound`` is below ``T − prune_margin(M)``, ``T`` the
    ``refine``-th largest value scored so far. The kernel's value exceeds the exact gain of
    its float32 ``z`` by less than the margin, so a skipped pair would score strictly below
    ``T``, which only grows: it is neither among the ``refine`` largest nor tied with the last.
    The set is then every scored pair at or above the final ``T``; if more than ``refine``
    are (a tie at the last place: ``argpartition``'s pick among ties depends on the whole
    array) or a value is NaN, the whole pool is scored as without ``prune``.
    """
    n = psi_pool.shape[0]
    k = min(refine, n)
    if 0 < k == n:
        return np.arange(n), 0
    if prune and k > 0:
        top, scored, _ = _pruned_top(psi_pool, samples, k)
        if top is not None:
            return top, scored.size
    rough = information_gain(psi_pool, samples, dtype=np.float32)
    return np.sort(np.argpartition(-rough, k - 1)[:k]), n


def prune_margin(m: int) -> float:
    """
    Return the pruning margin (bits) for M samples: ``PRUNE_TOL`` or 10× the kernel's error.

    The float32 kernel's gain exceeds the exact gain of its ``z`` by at most ``h(δ) + (M +
    12)·u/ln 2`` bits, ``u = 2⁻²⁴``: ``p̄`` is a float32 sum of M terms ``|p − ½| ≤ ½``, each
    within 6u (exp and log within 4 ulp), so it is off by ``δ ≤ (M + 11)·u/2``, which moves
    ``H(p̄)`` by at most the binary entropy ``h(δ)``; the mean of ``H(p_m) ≤ ln 2`` (two M-term
    sums and a subtraction) is off by ``(M + 12)·u`` nats. For M = 100: 7.5e-5 bits.
    """
    u = 2.0 ** -24
    dp = min(0.5, (m + 11) * u / 2)
    h = -(dp * np.log2(dp) + (1 - dp) * np.log2(1 - dp))
    return max(PRUNE_TOL, 10 * (h + (m + 12) * u / LN2))


def _pruned_top(psi_pool: np.ndarray, samples: np.ndarray, k: int, chunk: int = CHUNK,
                block: int = 1024, whole: float = 0.5, give_up: float = 0.6
                ) -> tuple[Optional[np.ndarray], np.ndarray, np.ndarray]:
    """
    Return ``top_candidates``'s set by pruned scoring (None: cannot tell), the pairs scored.

    The pairs scored are returned as their indices and float32-kernel gains. A chunk with a
    share ``whole`` of its rows kept is scored whole by ``_chunk_gains``, as in
    ``information_gain``. Otherwise its product ``z`` is made whole and its kept rows packed;
    once about ``block`` rows are packed the element-wise work runs on them at once (each
    entry's arithmetic does not depend on its neighbours), and the two BLAS row sums are taken
    chunk by chunk on a (c, M) buffer holding the kept rows at their places: each call has the
    shape it has in ``information_gain`` and none mixes rows, so a kept row gets bitwise the
    value it gets there. Bounds are computed 16 chunks at a time. Once an eighth of the pool
    (16 chunks at least) is seen with a share above ``give_up`` scored, pruning does not pay:
    ``information_gain`` scores the rest (from a chunk boundary, so in the same chunks).
    """
    w_t = np.ascontiguousarray(np.asarray(samples, dtype=np.float32).T)
    n, m = psi_pool.shape[0], w_t.shape[1]
    tol, top = prune_margin(m), _Threshold(k)
    z_c, g = (np.zeros((min(chunk, n), m), np.float32) for _ in range(2))
    packed = [np.empty((block + chunk, m), np.float32) for _ in range(4)]
    ones = np.ones(m, np.float32)
    idx, val, lo, b_lo, bound, seen = [], [], 0, 0, np.empty(0), 0
    start = max(n // 8, 16 * chunk)
    with single_thread():
        while lo < n:
            parts, tot, stop = [], 0, False
            while lo < n and tot < block:
                if lo >= start and seen > give_up * lo:
                    stop = True
                    break
                hi = min(lo + chunk, n)
                if hi > b_lo + bound.size:
                    b_lo, bound = lo, gain_bound(psi_pool[lo:lo + 16 * chunk], samples)
                keep = np.flatnonzero(~(bound[lo - b_lo:hi - b_lo] < top.t - tol))
                rows = np.asarray(psi_pool[lo:hi], dtype=np.float32) if keep.size else None
                if keep.size and keep.size >= whole * (hi - lo):
                    val.append(top.add(_chunk_gains(rows, w_t, ones, z_c[:hi - lo],
                                                    *(b[:hi - lo] for b in packed[1:]))))
                    idx.append(np.arange(lo, hi))
                    seen += hi - lo
                elif keep.size:
                    np.matmul(rows, w_t, out=z_c[:hi - lo])
                    np.take(z_c[:hi - lo], keep, axis=0, out=packed[0][tot:tot + keep.size])
                    parts.append((hi - lo, keep, tot, lo))
                    tot += keep.size
                lo = hi
            if tot:
                sums = _entropy_sums(*(b[:tot] for b in packed),
                                     lambda a: _chunk_row_sums(a, parts, g, ones))
                val.append(top.add(_gain_bits(*sums, m)))
                idx.append(np.concatenate([keep + c_lo for _, keep, _, c_lo in parts]))
                seen += tot
            if stop:
                val.append(information_gain(psi_pool[lo:], samples, chunk, np.float32))
                idx.append(np.arange(lo, n))
                break
    idx, val = np.concatenate(idx), np.concatenate(val)
    last = np.partition(val, val.size - k)[val.size - k]           # the k-th largest scored
    chosen = np.flatnonzero(val >= last)
    if np.isnan(val).any() or chosen.size != k:
        return None, idx, val
    return np.sort(idx[chosen]), idx, val


class _Threshold:
    """The ``k``-th largest of the gains added so far, ``t`` (−inf until ``k`` are added)."""

    def __init__(self, k: int) -> None:
        self.k, self.best, self.t = k, np.empty(0), -np.inf

    def add(self, gains: np.ndarray) -> np.ndarray:
        """Take ``gains`` into account and return them."""
        self.best = np.concatenate([self.best, gains])
        if self.best.size >= self.k:
            self.best = np.partition(self.best, self.best.size - self.k)[self.best.size - self.k:]
            self.t = self.best[0]
        return gains


def _chunk_row_sums(a: np.ndarray, parts: list, g: np.ndarray, ones: np.ndarray) -> np.ndarray:
    """Return ``a @ ones`` of packed rows: per chunk ``(c, keep, offset, _)``, a (c, M) product."""
    out = np.empty(a.shape[0], a.dtype)
    for c, keep, off, _ in parts:
        g[keep] = a[off:off + keep.size]
        out[off:off + keep.size] = (g[:c] @ ones)[keep]
    return out


def _information_gain_log_sigmoid(psi: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """Information gain (bits) of a few rows in float64, by ``log σ`` (the earlier kernel)."""
    z = np.asarray(psi, dtype=float) @ np.asarray(samples, dtype=float).T      # (c, M)
    lp1 = _log_sigmoid(z)
    p1 = np.exp(lp1)
    neg_h = (lp1 - z + p1 * z).mean(axis=1)                       # −mean_m H(p_m)
    return (_answer_entropy(p1.mean(axis=1)) + neg_h) / LN2
