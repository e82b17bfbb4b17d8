"""
What the lookahead learner believes about one answer, and the figures it reads off its belief.

A particle is ``(w_n, T_t, ε_e)``: a bank weight, a temperature and a lapse rate (issue 23).
A user with lapse rate ε answers at random (A or B, ε/2 each) with probability ε, and by
Davidson's tie model otherwise:

    P(A) = ε/2 + (1 − ε) e^{Δ/2T} / (2 cosh(Δ/2T) + ν)
    P(B) = ε/2 + (1 − ε) e^{−Δ/2T} / (2 cosh(Δ/2T) + ν)
    P(same) = (1 − ε) ν / (2 cosh(Δ/2T) + ν)

``ε = 0`` is the tie model of issue 12 exactly, ``ν = 0`` with ``ε = 0`` the logistic user of
the paper's eq. 9. A lapse bounds what one answer can say (at most ``(1 − ε/2) / (ε/2)``), so a
slip on an easy question no longer buries the true weight.

Because the lapse part does not depend on the pair, the outcome masses over the particles are
those of a lapse-free belief with weights ``W[n, t] = Σ_e π[n, t, e] (1 − ε_e)`` plus a
constant ``C[n] = Σ_{t, e} π[n, t, e] ε_e / 2`` added to A and B (``noise_weights``): the
lapse grid costs the lookahead kernels one vector add, whatever its size.
"""

from __future__ import annotations

import numpy as np
from pref_learning_ros.core.bank import Bank

TIE_FLOOR = 1e-300
STOP_CHANCE = 0.1          # the stop's promise: at most this chance of an error above τ
STOP_TAUS = (0.1, 0.05, 0.02)          # the thresholds the study checks the promise at


def davidson_probs(delta: np.ndarray, temperature: np.ndarray, nu: float) -> np.ndarray:
    """
    Return ``P(A), P(B), P(same)`` (stacked on a new first axis) of Davidson's tie model.

    ``delta`` and ``temperature`` broadcast; ``nu = 0`` gives the logistic pair exactly. One
    ``exp`` per entry: numerator and denominator are divided by ``e^{|x|/2}``, ``x = Δ/T``.
    """
    x = np.asarray(delta, dtype=float) / np.asarray(temperature, dtype=float)
    e = np.exp(-np.abs(x))
    if nu <= 0.0:
        den = 1.0 + e
        hi, lo, tie = 1.0 / den, e / den, np.zeros_like(e)
    else:
        s = np.sqrt(e)
        den = 1.0 + e + nu * s
        hi, lo, tie = 1.0 / den, e / den, nu * s / den
    pos = x >= 0
    return np.stack([np.where(pos, hi, lo), np.where(pos, lo, hi), tie])


def lapse_probs(probs: np.ndarray, lapse: np.ndarray) -> np.ndarray:
    """Return ``P(A), P(B), P(same)`` with lapse rate ``lapse`` (broadcast) over ``probs``."""
    keep = 1.0 - np.asarray(lapse, dtype=float)
    half = 0.5 * np.asarray(lapse, dtype=float)
    return np.stack([half + keep * probs[0], half + keep * probs[1], keep * probs[2]])


def outcome_probs(delta: np.ndarray, scale: np.ndarray, likelihood: str, temperature: np.ndarray,
                  nu: float, p: float, rel: float) -> np.ndarray:
    """
    Return the answer probabilities ``P(A), P(B), P(same)`` on a new first axis.

    ``delta = u(A) − u(B)`` and ``scale = max(|u(A)|, |u(B)|)`` broadcast with ``temperature``.
    For the p-model the three are ``p``/``1 − p`` by agreement (not a distribution over
    answers: "same" is a separate band, see ``answer_loglik``).
    """
    if likelihood == 'pmodel':
        shape = np.broadcast(delta, temperature).shape
        agree = [delta >= 0, delta <= 0, np.abs(delta) <= rel * scale]
        return np.stack([np.broadcast_to(np.where(g, p, 1.0 - p), shape) for g in agree])
    return davidson_probs(delta, temperature, nu)


def answer_loglik(delta: np.ndarray, scale: np.ndarray, choice: int, likelihood: str,
                  temperature: np.ndarray, nu: float, p: float, rel: float,
                  lapse: np.ndarray | float = 0.0) -> np.ndarray:
    """
    Log-likelihood of one answer for utility differences ``delta`` (broadcast with temperature).

    ``scale`` is ``max(|u(A)|, |u(B)|)`` (the p-model's "same" tolerance); choice 0 = A, 1 = B,
    2 = about the same. A logistic learner with ``nu = 0`` scores "same" as if ``nu`` were 1,
    so such an answer still counts as evidence that the two utilities are close. ``lapse``
    (logistic only) broadcasts with the result: the lapse rates of the particles.
    """
    if likelihood == 'logistic' and choice == 2 and nu <= 0:
        nu = 1.0
    probs = outcome_probs(delta, scale, likelihood, temperature, nu, p, rel)
    lapse = np.asarray(lapse, dtype=float)
    if lapse.ndim:                                   # one trailing axis: the lapse grid
        probs = np.broadcast_to(probs[..., None], probs.shape + lapse.shape)
    if likelihood == 'logistic' and np.any(lapse > 0):
        probs = lapse_probs(probs, lapse)
    return np.log(np.maximum(probs[choice], TIE_FLOOR))


def noise_weights(pi: np.ndarray, lapses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return ``W`` (N, G) and ``C`` (N,) of a belief ``pi`` over (weights, temperatures, lapses).

    ``m_o = Σ_t W[:, t] P_o(T_t) + C`` for o = A, B and ``Σ_t W[:, t] P_same(T_t)``: the outcome
    masses of the lapse model (module docstring). With the single lapse 0, ``W`` is ``pi``.
    """
    if pi.ndim == 2:
        return pi, np.zeros(pi.shape[0])
    if len(lapses) == 1 and lapses[0] == 0.0:
        return pi[:, :, 0], np.zeros(pi.shape[0])
    w = pi @ (1.0 - lapses)
    return w, (pi @ (0.5 * lapses)).sum(axis=1)


def regret_matrix(bank: Bank, form: str) -> np.ndarray:
    """Return ``R[c, j]``: regret of bank path ``c`` for bank weight ``j``, (P, N), ≥ 0."""
    if form == 'ratio':
        return bank.path_regret('excess')
    return bank.u_star[None, :] - bank.utilities


def bayes_path(regrets: np.ndarray, pi_w: np.ndarray, allowed: np.ndarray) -> tuple[int, float]:
    """Return the allowed path with the least expected regret ``R @ π`` and that regret."""
    risk = np.where(allowed, regrets @ pi_w, np.inf)
    c = int(np.argmin(risk))
    return c, float(risk[c])


def exceed_probability(excess_row: np.ndarray, pi_w: np.ndarray, tau: float) -> float:
    """
    Return the posterior probability that the path's excess regret is above ``tau``.

    ``excess_row[n]`` is the path's ``(u*(w_n) − u(c, w_n)) / |u*(w_n)|``, the path error had
    ``w_n`` been the user's weight; ``pi_w`` the belief over the weights (noise summed out).
    """
    return float(pi_w[excess_row > tau].sum())


def tempered_weights(log_post: np.ndarray, log_prior: np.ndarray | float, gamma: float
                     ) -> np.ndarray:
    """
    Return the weights' marginal of the belief ``log prior + γ (log post − log prior)``.

    ``log_post`` is (N, G, E) with ``log_prior`` included (broadcast); γ = 1 is the posterior.
    """
    t = log_post if gamma == 1.0 else log_prior + gamma * (log_post - log_prior)
    w = np.exp(t - t.max())
    return w.sum(axis=(1, 2)) / w.sum()
