"""
The lookahead's Davidson kernels, split so the posterior-independent part is computed once.

A pair of bank paths ``(a, b)`` has the same answer probabilities ``P(o | Δ_ab(w_n), T_t)`` at
every query: they depend on the bank and the temperature grid, never on the answers. Only
their contraction with the posterior, ``m_o[b, n] = Σ_t π[n, t] P(o | …)``, changes.
``outcome_probabilities`` is the first part, ``masses_of`` the second, and ``PairCache`` keeps
the first per pair (computed once, least recently used dropped above a memory budget), so a
query costs the contraction and the regret products only, not one ``exp`` per particle and pair.
The numbers are those of the one-shot ``outcome_masses`` bit for bit: the same float32 operations
on the same values, and the same ``einsum`` over blocks of the same shape and layout.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Optional

import numpy as np


def outcome_probabilities(delta: np.ndarray, temps: np.ndarray, nu: float,
                          dtype=np.float32) -> list[np.ndarray]:
    """
    Return ``P(A)``, ``P(A) + P(B)`` (and ``P(same)`` if ν > 0), each (B, N, G), in ``dtype``.

    ``delta`` is ``u(a) − u(b)`` per pair and bank weight, (B, N); ``temps`` the grid, (G,).
    One ``exp`` per entry: numerator and denominator are divided by ``e^{|x|/2}``, ``x = Δ/T``.
    """
    x = (delta.astype(dtype)[:, :, None] / temps.astype(dtype)[None, None, :])     # (B, N, G)
    s = np.exp(-0.5 * np.abs(x))                                                 # e^{-|x|/2}
    e = s * s
    inv = 1.0 / (1.0 + e + dtype(nu) * s)
    out = [np.where(x >= 0, inv, e * inv), (1.0 + e) * inv]                         # P(A), P(A|B)
    if nu > 0:
        out.append(dtype(nu) * s * inv)
    return out


def masses_of(probs: list[np.ndarray], pi: np.ndarray, dtype=np.float32) -> list[np.ndarray]:
    """Return ``m_A, m_B`` (and ``m_same``), (B, N) float64, from ``outcome_probabilities``."""
    p = pi.astype(dtype)[None]
    sums = [np.einsum('bng,bng->bn', q, np.broadcast_to(p, q.shape)) for q in probs]
    out = [sums[0], sums[1] - sums[0]] + sums[2:]
    return [m.astype(float) for m in out]


def outcome_masses(delta: np.ndarray, pi: np.ndarray, temps: np.ndarray, nu: float,
                   dtype=np.float32) -> list[np.ndarray]:
    """
    Return ``m_o[b, n] = Σ_t π[n, t] P(o | Δ[b, n], T_t)`` for o = A, B (and same if ν > 0).

    The Davidson probabilities of ``lookahead.davidson_probs`` with one ``exp`` per entry, in
    ``dtype`` (float32 by default: SIMD ``exp``; the query scores need no more digits).
    """
    return masses_of(outcome_probabilities(delta, temps, nu, dtype), pi, dtype)


class PairCache:
    """
    ``outcome_probabilities`` of bank path pairs, computed once per pair and reused.

    ``block(a, b)`` returns the stacked (B, N, G) arrays of the pairs ``(a[k], b[k])``, exactly
    as ``outcome_probabilities(utilities[a] − utilities[b], …)`` would. Pairs are kept until
    they hold more than ``budget_bytes``, the least recently used first out; the last few
    blocks asked for are kept stacked as well (a learner whose candidate pairs do not change,
    every pair of a small bank, then copies nothing).
    """

    def __init__(self, utilities: np.ndarray, temps: np.ndarray, nu: float, dtype=np.float32,
                 budget_bytes: int = 64 << 20, blocks: int = 4):
        self._util, self._temps, self._nu, self._dtype = utilities, temps, nu, dtype
        n_out = 3 if nu > 0 else 2
        per_pair = n_out * utilities.shape[1] * len(temps) * np.dtype(dtype).itemsize
        self._limit = max(1, budget_bytes // max(1, per_pair))
        self._pairs: OrderedDict[tuple[int, int], list[np.ndarray]] = OrderedDict()
        self._blocks: OrderedDict[bytes, list[np.ndarray]] = OrderedDict()
        self._n_blocks = blocks

    def block(self, a: np.ndarray, b: np.ndarray) -> list[np.ndarray]:
        """Return the outcome probabilities of the pairs ``(a[k], b[k])``, each (B, N, G)."""
        key = np.stack([a, b]).astype(np.int64).tobytes()
        hit = self._blocks.get(key)
        if hit is not None:
            self._blocks.move_to_end(key)
            return hit
        keys = list(zip(a.tolist(), b.tolist()))
        missing = [k for k in dict.fromkeys(keys) if k not in self._pairs]
        if missing:
            ma, mb = np.array(missing).T
            new = outcome_probabilities(self._util[ma] - self._util[mb], self._temps,
                                        self._nu, self._dtype)
            for r, k in enumerate(missing):
                self._pairs[k] = [q[r].copy() for q in new]
        rows = [self._pairs[k] for k in keys]
        for k in keys:
            self._pairs.move_to_end(k)
        out = [np.stack([row[o] for row in rows]) for o in range(len(rows[0]))]
        while len(self._pairs) > max(self._limit, len(keys)):
            self._pairs.popitem(last=False)
        self._blocks[key] = out
        while len(self._blocks) > self._n_blocks:
            self._blocks.popitem(last=False)
        return out


def _slab_masses(delta: np.ndarray, pi: np.ndarray, temps: np.ndarray, nu: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return ``m_A, m_B`` (B, N) float32: the Davidson masses, one temperature slab at a time.

    ``h = e^{−x/2}`` with ``x = Δ/T`` clipped to ±80 (beyond it a probability is below 1e-17):
    ``P(A) = 1/(1 + h² + ν h)``, ``P(B) = h² P(A)``. A slab of (B, N) stays in cache, and a
    temperature the posterior has ruled out (no mass left) is skipped.
    """
    d = delta.astype(np.float32)
    m_a, m_b = np.zeros_like(d), np.zeros_like(d)
    x, h, h2 = np.empty_like(d), np.empty_like(d), np.empty_like(d)
    for g, t in enumerate(temps):
        w = pi[:, g].astype(np.float32)
        if not w.any():
            continue
        np.multiply(d, np.float32(-0.5 / t), out=x)
        np.clip(x, -40.0, 40.0, out=x)
        np.exp(x, out=h)
        np.multiply(h, h, out=h2)
        np.multiply(h, np.float32(nu), out=x)
        x += h2
        x += 1.0
        np.divide(w, x, out=x)                    # π P(A)
        m_a += x
        x *= h2                                   # π P(B)
        m_b += x
    return m_a, m_b


def pruned_posterior_regret(utilities: np.ndarray, regrets: np.ndarray, pi: np.ndarray,
                            temps: np.ndarray, pairs: np.ndarray, allowed: np.ndarray,
                            nu: float, prune: float = 1e-9, block: int = 256,
                            offset: Optional[np.ndarray] = None) -> np.ndarray:
    """
    Score pairs as ``lookahead.expected_posterior_regret`` does (logistic), 2-4x faster.

    Three approximations, each far below the score gaps that decide a query: weights whose
    posterior mass is below ``prune`` × the largest are left out (each score moves by at most
    ``prune · N · max R``); the regret products ``m_o @ Rᵀ`` are float32; the last outcome's
    product is the posterior's minus the others' (the outcome masses sum to the posterior).
    With ~170 paths and every pair of the 100 most plausible, the products are the cost.
    A lapse belief passes ``lookahead_model.noise_weights``: ``pi`` is ``W`` and ``offset`` is
    ``C`` (the lapse mass, added to A and B), so weights are kept by their whole mass.
    """
    pw = pi.sum(axis=1) + (0.0 if offset is None else 2.0 * offset)
    keep = pw > prune * pw.max()
    off = None if offset is None or not offset.any() else offset[keep].astype(np.float32)
    util = utilities[:, keep]
    pik = np.where(pi[keep] > prune * pi.max(), pi[keep], 0.0)       # particles, likewise
    reg = np.ascontiguousarray(np.where(allowed[:, None], regrets, 0.0)[:, keep].T,
                               dtype=np.float32)                          # (N', P)
    prior_risk = pw[keep].astype(np.float32) @ reg                        # (P,)
    out = np.empty(len(pairs))
    for lo in range(0, len(pairs), block):
        a, b = pairs[lo:lo + block, 0], pairs[lo:lo + block, 1]
        m_a, m_b = _slab_masses(util[a] - util[b], pik, temps, nu)
        if off is not None:
            m_a += off
            m_b += off
        risks = [m_a @ reg] + ([m_b @ reg] if nu > 0 else [])           # "same": complement
        risks.append(prior_risk[None, :] - sum(risks))
        total = np.zeros(len(a))
        for risk in risks:
            risk[:, ~allowed] = np.inf                                   # never chosen
            total += risk.min(axis=1)
        out[lo:lo + block] = total
    return out
