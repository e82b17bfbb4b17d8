"""
Expected-posterior-regret learning over Ω, with the user's noise scale learned jointly.

The belief is a posterior over particles ``(w_j, T_t)``: every bank weight paired with every
temperature of a log-spaced grid, uniform prior. Answers enter through ``answer_loglik``:

* ``logistic``: Davidson's tie model over utilities, ``P(A) = e^{Δ/2T} / (2 cosh(Δ/2T) + ν)``,
  ``P(same) = ν / (2 cosh(Δ/2T) + ν)`` with ``Δ = u(A) − u(B)``. ``ν = 0`` is the logistic user
  of eq. 9 exactly (no "same" answers); a single grid value ``T`` is a learner told the noise.
* ``pmodel``: the paper's p-model, ``p`` if the answer agrees with ``w`` and ``1 − p`` if not,
  where "same" agrees when ``|Δ| ≤ rel · max(|u(A)|, |u(B)|)`` (scale-free, like the p-model).

The estimate is the Bayes-optimal path: the bank path ``c`` with the least posterior expected
regret ``Σ_j π(w_j) R(c, w_j)``. The query is the pair of bank paths whose answer minimises the
expected regret of the path chosen after it (a one-step lookahead, ``expected_posterior_regret``).
``R`` is the difference regret ``u*(w) − u(c, w)`` or the paper's excess ratio.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.blas_threads import single_thread
from pref_learning_ros.core.learning import Answer, answer_for, NoQueryError, Query
from pref_learning_ros.core.lookahead_kernels import (masses_of, outcome_masses, PairCache,
                                                      pruned_posterior_regret)
from pref_learning_ros.core.lookahead_model import (answer_loglik, bayes_path,  # noqa: F401
                                                    davidson_probs, exceed_probability,
                                                    noise_weights, outcome_probs,
                                                    regret_matrix, STOP_CHANCE,
                                                    tempered_weights, TIE_FLOOR)
from pref_learning_ros.core.methods import LOOKAHEAD_METHODS
from pref_learning_ros.core.model import utility
from pref_learning_ros.core.queries import RowAnswer

LIKELIHOODS = ('logistic', 'pmodel')
REGRETS = ('difference', 'ratio')
KERNELS = ('exact', 'pruned')


def expected_posterior_regret(utilities: np.ndarray, regrets: np.ndarray, pi: np.ndarray,
                              temps: np.ndarray, pairs: np.ndarray, allowed: np.ndarray,
                              likelihood: str, nu: float, p: float, rel: float,
                              block: int = 256, dtype=np.float32,
                              cache: Optional[PairCache] = None,
                              offset: Optional[np.ndarray] = None) -> np.ndarray:
    """
    Score each pair ``(a, b)`` by ``Σ_o min_c Σ_{j,t} π_{jt} P(o | a, b, w_j, T_t) R(c, w_j)``.

    ``pi`` is the normalised posterior, (N, G) over weights × temperatures; the result is the
    expected regret of the Bayes path after the answer, (pairs,), computed ``block`` pairs at a
    time. Outcomes are A and B, plus "same" for a logistic learner with ``ν > 0`` or a p-model
    learner with ``rel > 0``. ``dtype`` is the logistic probabilities' precision; a ``cache``
    (built on the same utilities, temperatures, ν and dtype) supplies the logistic pairs'
    probabilities instead of computing them again, with the same numbers. A lapse belief
    passes ``noise_weights``: ``pi`` is then ``W`` and ``offset`` is ``C``, added to the masses
    of A and B (logistic only).
    """
    with single_thread():           # tiny products: OpenBLAS threads only spin (blas_threads)
        return _expected_posterior_regret(utilities, regrets, pi, temps, pairs, allowed,
                                          likelihood, nu, p, rel, block, dtype, cache, offset)


def _expected_posterior_regret(utilities, regrets, pi, temps, pairs, allowed, likelihood, nu,
                               p, rel, block, dtype, cache, offset) -> np.ndarray:
    finite = np.where(allowed[:, None], regrets, 0.0)
    out = np.empty(len(pairs))
    for lo in range(0, len(pairs), block):
        a, b = pairs[lo:lo + block, 0], pairs[lo:lo + block, 1]
        if likelihood == 'logistic':
            masses = (masses_of(cache.block(a, b), pi, dtype) if cache is not None
                      else outcome_masses(utilities[a] - utilities[b], pi, temps, nu, dtype))
            if offset is not None:
                masses = [masses[0] + offset, masses[1] + offset] + masses[2:]
        else:
            delta = utilities[a] - utilities[b]                       # (B, N)
            scale = np.maximum(np.abs(utilities[a]), np.abs(utilities[b]))
            probs = outcome_probs(delta, scale, likelihood, np.ones(1), nu, p, rel)
            masses = [probs[o] * pi[:, 0] for o in ((0, 1, 2) if rel > 0 else (0, 1))]
        total = np.zeros(len(a))
        for m in masses:
            risk = m @ finite.T                                               # (B, P)
            risk[:, ~allowed] = np.inf                                       # never chosen
            total += risk.min(axis=1)
        out[lo:lo + block] = total
    return out


def candidate_pairs(mass: np.ndarray, top: int) -> np.ndarray:
    """
    Return every pair ``a < b`` of the ``top`` paths with the most posterior mass, (K, 2).

    A negative mass marks a path that may not be asked (no weight of Ω has it as optimum):
    it is never a candidate, even when ``top`` exceeds the paths that may be. ``top = 0``:
    every path that may be asked.
    """
    order = np.argsort(-mass, kind='stable')[:max(2, top) if top else None]
    keep = np.sort(order[mass[order] >= 0.0])
    a, b = np.triu_indices(len(keep), k=1)
    return np.stack([keep[a], keep[b]], axis=1)


@dataclass(frozen=True)
class LookaheadSettings:
    """What a lookahead learner assumes and how it asks (one method name = one setting)."""

    likelihood: str = 'logistic'
    regret: str = 'difference'
    acquisition: str = 'lookahead'           # 'lookahead' | 'max-regret' (eq. 13 on π)
    temperatures: tuple[float, ...] = tuple(np.geomspace(0.1, 10.0, 7).round(6))
    nu: float = 1.0                          # Davidson tie parameter (0: no "same" answers)
    p: float = 0.85                          # p-model
    rel: float = 0.05                        # p-model "same" tolerance
    top_paths: int = 30                      # pairs of the K most plausible paths (0: all)
    estimate_regret: Optional[str] = None    # the estimate's loss (None: the same as regret)
    kernel: str = 'exact'                    # 'pruned': lookahead_kernels.pruned_posterior_regret
    lapses: tuple[float, ...] = (0.0,)       # lapse-rate grid ε (logistic): lookahead_model
    lapse_prior: Optional[tuple[float, ...]] = None     # prior over the lapse grid (None: flat)
    stop_temper: float = 1.0                 # γ: the stop reads the answers' evidence × γ

    def __post_init__(self) -> None:
        if self.likelihood not in LIKELIHOODS:
            raise ValueError(f'likelihood must be one of {LIKELIHOODS}, got {self.likelihood!r}')
        if self.regret not in REGRETS:
            raise ValueError(f'regret must be one of {REGRETS}, got {self.regret!r}')
        if self.acquisition not in ('lookahead', 'max-regret'):
            raise ValueError(f'acquisition must be lookahead or max-regret, '
                             f'got {self.acquisition!r}')
        if not self.temperatures or min(self.temperatures) <= 0:
            raise ValueError('temperatures must be a non-empty list of values > 0')
        if self.estimate_regret not in (None,) + REGRETS:
            raise ValueError(f'estimate_regret must be None or one of {REGRETS}, '
                             f'got {self.estimate_regret!r}')
        if self.kernel not in KERNELS or (self.kernel == 'pruned'
                                          and self.likelihood != 'logistic'):
            raise ValueError(f'kernel must be one of {KERNELS} (pruned: logistic only), '
                             f'got {self.kernel!r}')
        if (not self.lapses or not all(0.0 <= e < 1.0 for e in self.lapses)
                or (self.likelihood == 'pmodel' and tuple(self.lapses) != (0.0,))):
            raise ValueError('lapses must be a non-empty list of values in [0, 1) '
                             '(the p-model: (0.0,) only)')
        if self.lapse_prior is not None and (len(self.lapse_prior) != len(self.lapses)
                                             or not all(w > 0 for w in self.lapse_prior)):
            raise ValueError('lapse_prior must give a weight > 0 to every lapse rate')
        if not 0.0 < self.stop_temper <= 1.0:
            raise ValueError(f'stop_temper must be in (0, 1], got {self.stop_temper!r}')
        if (self.nu < 0 or not 0.5 < self.p < 1.0 or self.rel < 0 or self.top_paths < 0
                or self.top_paths == 1):
            raise ValueError('need nu >= 0, 0.5 < p < 1, rel >= 0 and top_paths 0 (all) or >= 2')


def max_regret_pair(regrets: np.ndarray, pi_w: np.ndarray, path_of: np.ndarray
                    ) -> tuple[int, int, float]:
    """
    Return the weight pair ``i < j`` of eq. 13 on ``π``.

    It maximises ``π_i π_j (R(P_i, w_j) + R(P_j, w_i))``; only pairs whose paths differ
    count; ties go to the lowest flat index.
    """
    pi = pi_w / pi_w.max()
    r = regrets[path_of]                                           # r[i, j] = R(P_i, w_j)
    obj = pi[:, None] * pi[None, :] * (r + r.T)
    n = len(pi)
    upper = np.arange(n)[None, :] > np.arange(n)[:, None]
    valid = upper & (path_of[:, None] != path_of[None, :])
    obj = np.where(valid, obj, -np.inf)
    k = int(np.argmax(obj))
    return k // n, k % n, float(obj.flat[k])


class LookaheadLearner:
    """
    Bayes learner over Ω × temperatures: Bayes-optimal path estimate, lookahead queries.

    ``Query.i``/``Query.j`` are bank weight indices (one representative weight per path), as for
    ``learning.Learner``, so the nodes and ``Session`` treat both alike. No randomness: the state
    follows from ``bank``, ``settings``, ``carried`` and ``history``, and ``replay`` rebuilds it
    exactly. ``carried`` holds answers given on other banks of the same weights, as feature rows
    (``queries.RowAnswer``, see ``carry``): they enter the belief first and are not ``history``.
    """

    def __init__(self, bank: Bank, settings: LookaheadSettings = LookaheadSettings(),
                 history: Optional[list[Answer]] = None, carried: Sequence[RowAnswer] = ()):
        self.bank, self.settings, self.carried = bank, settings, tuple(carried)
        pmodel = settings.likelihood == 'pmodel'
        self._temps = np.array([1.0] if pmodel else settings.temperatures, dtype=float)
        self._regrets = regret_matrix(bank, settings.regret)              # acquisition loss
        self._est_regrets = (self._regrets if settings.estimate_regret in (None, settings.regret)
                             else regret_matrix(bank, settings.estimate_regret))
        self._excess = bank.path_regret('excess')                          # the stopping figure
        self._util = bank.utilities                                        # (P, N)
        self._allowed = np.zeros(bank.n_paths, dtype=bool)
        self._allowed[bank.path_of] = True                                 # paths with a cell
        self._rep = np.full(bank.n_paths, -1)
        self._rep[bank.path_of[::-1]] = np.arange(bank.size)[::-1]         # first weight per path
        self._lapses = np.array(settings.lapses, dtype=float)
        self._log_post = np.zeros((bank.size, len(self._temps), len(self._lapses)))
        self._log_prior = (0.0 if settings.lapse_prior is None
                           else np.log(np.asarray(settings.lapse_prior, dtype=float)))
        self._log_post += self._log_prior
        self._pair_cache = PairCache(self._util, self._temps, settings.nu)   # answer-independent
        self.history: list[Answer] = []
        self._pending: Optional[Query] = None
        for r in self.carried:
            self._add(utility(r.a, bank.weights, bank.sense), utility(r.b, bank.weights,
                                                                      bank.sense), r.choice)
        for a in history or []:
            self._apply(a)

    @classmethod
    def replay(cls, bank: Bank, history: list[Answer], **kw) -> 'LookaheadLearner':
        return cls(bank, history=list(history), **kw)

    def replayed(self, history: list[Answer]) -> 'LookaheadLearner':
        """Return a fresh learner with these settings that has replayed ``history``."""
        return LookaheadLearner(self.bank, self.settings, list(history), self.carried)

    # -- belief -------------------------------------------------------------------------------
    @property
    def iteration(self) -> int:
        return len(self.history)

    @property
    def particle_posterior(self) -> np.ndarray:
        """Return the normalised posterior over (weights, temperatures, lapses), (N, G, E)."""
        w = np.exp(self._log_post - self._log_post.max())
        return w / w.sum()

    @property
    def joint_posterior(self) -> np.ndarray:
        """Return the normalised posterior over (weights, temperatures), (N, G)."""
        return self.particle_posterior.sum(axis=2)

    @property
    def lapse_posterior(self) -> np.ndarray:
        """Return the marginal posterior over the lapse grid, (E,)."""
        return self.particle_posterior.sum(axis=(0, 1))

    @property
    def posterior(self) -> np.ndarray:
        """Return the marginal posterior over the bank weights, (N,)."""
        return self.joint_posterior.sum(axis=1)

    @property
    def log_posterior(self) -> np.ndarray:
        with np.errstate(divide='ignore'):
            return np.log(self.posterior)

    @property
    def temperature_posterior(self) -> np.ndarray:
        """Return the marginal posterior over the temperature grid, (G,)."""
        return self.joint_posterior.sum(axis=0)

    def estimate_path(self) -> int:
        """Return the Bayes-optimal bank path: least expected regret under the posterior."""
        return bayes_path(self._est_regrets, self.posterior, self._allowed)[0]

    def estimate_features(self) -> np.ndarray:
        return self.bank.features[self.estimate_path()]

    def estimate(self) -> np.ndarray:
        """Return the most plausible bank weight whose optimal path is the Bayes path."""
        pi = self.posterior
        cell = self.bank.path_of == self.estimate_path()
        return self.bank.weights[int(np.argmax(np.where(cell, pi, -1.0)))].copy()

    @property
    def open_regret(self) -> float:
        """Return the stopping figure: the posterior expected excess regret of the estimate."""
        if self.bank.n_paths < 2:
            return 0.0
        return float(self._excess[self.estimate_path()] @ self.posterior)

    def exceed_probability(self, tau: float) -> float:
        """
        Return the chance, under the stop's belief, that the estimate's path error exceeds ``tau``.

        The stop's belief is the posterior with the answers' log-likelihood scaled by
        ``stop_temper`` γ (a tempered posterior: γ < 1 reads each answer as less evidence, for a
        belief whose model is not the user's); γ = 1 is the posterior itself.
        """
        if self.bank.n_paths < 2:
            return 0.0
        pi_w = tempered_weights(self._log_post, self._log_prior, self.settings.stop_temper)
        return exceed_probability(self._excess[self.estimate_path()], pi_w, tau)

    def should_stop(self, threshold: float) -> bool:
        """Stop when the chance of a path error above ``threshold`` is below ``STOP_CHANCE``."""
        return self.exceed_probability(threshold) < STOP_CHANCE

    # -- questions ----------------------------------------------------------------------------
    def _select(self) -> tuple[int, int, float]:
        if self.bank.n_paths < 2:
            raise NoQueryError('every weight in the bank has the same optimal path')
        st = self.settings
        pi, offset = noise_weights(self.particle_posterior, self._lapses)
        pi_w = pi.sum(axis=1) + 2.0 * offset
        offset = offset if offset.any() else None
        if st.acquisition == 'max-regret':
            i, j, v = max_regret_pair(self._regrets, pi_w, self.bank.path_of)
            return self.bank.path_of[i], self.bank.path_of[j], v
        mass = np.bincount(self.bank.path_of, weights=pi_w, minlength=self.bank.n_paths)
        pairs = candidate_pairs(np.where(self._allowed, mass, -1.0), st.top_paths)
        if st.kernel == 'pruned':
            with single_thread():
                score = pruned_posterior_regret(self._util, self._regrets, pi, self._temps,
                                                pairs, self._allowed, st.nu, offset=offset)
        else:
            score = expected_posterior_regret(self._util, self._regrets, pi, self._temps,
                                              pairs, self._allowed, st.likelihood, st.nu, st.p,
                                              st.rel, cache=self._pair_cache, offset=offset)
        k = int(np.argmin(score))
        return int(pairs[k, 0]), int(pairs[k, 1]), float(score[k])

    def select(self) -> Query:
        """Return the next query (the same object until it is answered)."""
        if self._pending is None:
            a, b, value = self._select()
            i, j = sorted((int(self._rep[a]), int(self._rep[b])))
            self._pending = Query(id=self.iteration + 1, i=i, j=j, value=value,
                                  fallback=self.open_regret <= 1e-12)
        return self._pending

    def query_features(self, q: Query) -> tuple[np.ndarray, np.ndarray]:
        po = self.bank.path_of
        return self.bank.paths[po[q.i]].features, self.bank.paths[po[q.j]].features

    def answer(self, query_id: int, choice: int) -> Answer:
        """Record the answer to the pending query (0: A, 1: B, 2: about the same)."""
        a = answer_for(self._pending, query_id, choice)
        self._apply(a)
        return a

    def _apply(self, a: Answer) -> None:
        n = self.bank.size
        if not (0 <= a.i < n and 0 <= a.j < n) or a.choice not in (0, 1, 2):
            raise ValueError(f'answer {a} does not fit this bank')
        self._add(self._util[self.bank.path_of[a.i]], self._util[self.bank.path_of[a.j]],
                  a.choice)
        self.history.append(a)

    def _add(self, ua: np.ndarray, ub: np.ndarray, choice: int) -> None:
        """Add one answer's log-likelihood, given path A's and B's utilities over Ω."""
        st = self.settings
        ll = answer_loglik((ua - ub)[:, None], np.maximum(np.abs(ua), np.abs(ub))[:, None],
                           choice, st.likelihood, self._temps[None, :], st.nu, st.p, st.rel,
                           self._lapses)
        self._log_post = self._log_post + ll
        self._pending = None


# the default's lapse grid: flat over {0, 0.05, 0.15}; of the grids tried on Mobile-S it was
# best or within 0.003 for every user, and the one that kept Driver's hardest user (run 117,
# docs/learners.md "Choosing the noise grid")
LAPSES = (0.0, 0.05, 0.15)
# the stop reads the answers at 0.35 of their weight: chosen with the wider lapse grid on
# Mobile-S runs 0–99; with this grid its promise fails in a few cells (docs/learners.md)
STOP_TEMPER = 0.35

# one LookaheadSettings per method name of methods.LOOKAHEAD_METHODS: the public default, then
# the learner study's variants (methods.STUDY_METHODS), which the CLI and the node do not offer
VARIANTS: dict[str, LookaheadSettings] = {
    'lookahead': LookaheadSettings(top_paths=100, kernel='pruned', lapses=LAPSES,
                                   stop_temper=STOP_TEMPER),
    'lookahead-top30': LookaheadSettings(),
    'lookahead-told': LookaheadSettings(temperatures=(1.0,), nu=0.0),
    'lookahead-nu0': LookaheadSettings(nu=0.0),
    'lookahead-ratio': LookaheadSettings(regret='ratio'),
    'lookahead-pmodel': LookaheadSettings(likelihood='pmodel', rel=0.0),
    'lookahead-pmodel-ratio': LookaheadSettings(likelihood='pmodel', regret='ratio', rel=0.0),
    'bayes-regret': LookaheadSettings(acquisition='max-regret'),
    'bayes-regret-ratio': LookaheadSettings(acquisition='max-regret', regret='ratio'),
    'lookahead-est-ratio': LookaheadSettings(estimate_regret='ratio'),
    'lookahead-told-est-ratio': LookaheadSettings(temperatures=(1.0,), nu=0.0,
                                                  estimate_regret='ratio'),
    # the issue-12 prototype: told T = 1, every pair of askable paths (~10x the work on Driver)
    'lookahead-told-all': LookaheadSettings(temperatures=(1.0,), nu=0.0, top_paths=0),
    # the issue-12 default: no lapse, every pair of the 100 most plausible paths, pruned
    'lookahead-wide': LookaheadSettings(top_paths=100, kernel='pruned'),
}
assert tuple(VARIANTS) == LOOKAHEAD_METHODS, 'methods.LOOKAHEAD_METHODS and VARIANTS differ'
