"""
Learn from MH posterior samples: information gain, volume removal, regret over the samples.

Information gain is the paper's "Entropy" baseline (MEL) and volume removal a further one (which
the paper discusses but does not plot); maximum regret over the samples is an ablation, as in
the authors' later scale-feedback work (CoRL 2021) and APReL. The MH sampler is ``core.mh``.

As in the published implementation the comparison uses: a logistic answer model, a uniform prior
on the unit ball (intersected with the admissible cone where a scenario has one), a
Metropolis–Hastings chain restarted from 0 at every update (step 0.1, burn-in 1000, thinning 50,
M = 100 kept samples), and a fixed pool of query pairs scored in chunks so memory stays bounded.
Pairs are given as difference rows ``ψ = s·(φ_A − φ_B)`` in the utility convention, so that
``P(A) = σ(w·ψ)`` for costs and rewards alike. The sample-regret ablation keeps this posterior
and replaces only the acquisition: the paper's eq. 13 evaluated on the samples instead of Ω.
The information-gain kernels live in ``core.information_gain`` (imported here as before).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from pref_learning_ros.core.bank import regret, REGRET_FORMS
from pref_learning_ros.core.information_gain import (best_information_gain,  # noqa: F401
                                                     information_gain)
from pref_learning_ros.core.learning import Answer, answer_for, NoQueryError, Query
from pref_learning_ros.core.mh import _log_sigmoid, log_likelihood, mh_samples, MHSettings
from pref_learning_ros.core.model import Sense, utility

SAMPLE_ACQUISITIONS = ('entropy', 'volume', 'regret')


def volume_removal(psi_pool: np.ndarray, samples: np.ndarray, chunk: int = 20_000
                   ) -> np.ndarray:
    """
    Score each pool pair by its expected volume removed, ``1 − Σ_o P̂(o)²``.

    ``P̂(o)`` is the sample-mean answer probability. Maximising it equals the published rule of
    minimising ``Σ_o (Σ_m p_o)²``. Its known flaw: a pair of identical paths (``P̂ = ½``)
    maximises it.
    """
    out = np.empty(psi_pool.shape[0])
    for lo in range(0, psi_pool.shape[0], chunk):
        p1 = np.exp(_log_sigmoid(psi_pool[lo:lo + chunk] @ np.asarray(samples).T)).mean(axis=1)
        out[lo:lo + chunk] = 1.0 - p1 ** 2 - (1.0 - p1) ** 2
    return out


def sample_regret_pair(paths: np.ndarray, samples: np.ndarray, log_weight: np.ndarray,
                       sense: Sense, form: str = 'excess') -> tuple[int, int, float, bool]:
    """
    Pick the pair of paths of maximum probabilistic symmetric regret over posterior samples.

    The paper's eq. 13, ``argmax π(w_m) π(w_n) [r(w_m, w_n) + r(w_n, w_m)]``, with the M samples
    in place of Ω. Each sample's optimal path is the best row of ``paths`` (a discrete
    trajectory set, as APReL does), ``r`` is ``bank.regret`` and ``π`` is ``exp(log_weight)``,
    the samples' unnormalised posterior, as eq. 13 weighs Ω. Sample pairs sharing an optimal
    path are masked in the excess form. Returns ``(path_i, path_j, value, fallback)``; when
    every sample has the same optimal path ``b`` (or no pair scores above 0), the fallback asks
    ``b`` against the path of least posterior-mean regret, its closest competitor.
    """
    if form not in REGRET_FORMS:
        raise ValueError(f'regret form must be one of {REGRET_FORMS}, got {form!r}')
    paths = np.atleast_2d(np.asarray(paths, dtype=float))
    if paths.shape[0] < 2:
        raise NoQueryError('the trajectory set holds fewer than two paths')
    u = utility(paths, samples, sense)                          # (P, M)
    m = u.shape[1]
    best = np.argmax(u, axis=0)                                 # P*(w_m), lowest index on ties
    u_star = u[best, np.arange(m)]
    r = regret(u[best], u_star, sense, form)                    # r[a, b] = r(w_a, w_b)
    pi = np.exp(np.asarray(log_weight, dtype=float) - np.max(log_weight))
    valid = np.triu(np.ones((m, m), dtype=bool), k=1)
    if form == 'excess':
        valid &= best[:, None] != best[None, :]
    obj = np.where(valid, pi[:, None] * pi[None, :] * (r + r.T), -np.inf)
    k = int(np.argmax(obj))
    if obj.flat[k] > 0.0:
        a, b = divmod(k, m)
        return int(best[a]), int(best[b]), float(obj.flat[k]), False
    consensus = int(np.bincount(best, weights=pi, minlength=paths.shape[0]).argmax())
    mean_r = (regret(u, u_star, sense, 'excess') * pi).sum(axis=1) / pi.sum()   # (P,)
    mean_r[consensus] = np.inf
    if form == 'excess':
        same = np.all(np.abs(paths - paths[consensus]) < 1e-9, axis=1)
        mean_r[same] = np.inf
    if not np.isfinite(mean_r).any():
        raise NoQueryError('every path in the trajectory set is the same')
    other = int(np.argmin(mean_r))
    return min(consensus, other), max(consensus, other), 0.0, True


@dataclass
class SampleLearner:
    """
    A learner with MH posterior samples: Entropy or volume over a pool, or regret over paths.

    ``entropy`` and ``volume`` score a fixed pool of pairs: ``pool_a`` and ``pool_b`` hold the
    feature rows of the two paths of each candidate. ``regret`` (the ablation) instead needs
    ``paths``, a trajectory set of feature rows, and asks pairs of them chosen by
    ``sample_regret_pair`` in regret form ``form``. The state follows from the pool or paths,
    the seed and the answer history.
    """

    pool_a: Optional[np.ndarray]
    pool_b: Optional[np.ndarray]
    sense: Sense
    method: str = 'entropy'
    cone: Optional[np.ndarray] = None
    seed: Optional[int] = None
    settings: MHSettings = MHSettings()
    history: list[Answer] = field(default_factory=list)
    paths: Optional[np.ndarray] = None
    form: str = 'excess'

    def replayed(self, history: list[Answer]) -> 'SampleLearner':
        """Return a fresh learner with these settings that has replayed ``history``."""
        return dataclasses.replace(self, history=list(history))

    def __post_init__(self) -> None:
        if self.method not in SAMPLE_ACQUISITIONS:
            raise ValueError(f'method must be one of {SAMPLE_ACQUISITIONS}, got {self.method!r}')
        if self.method == 'regret':
            if self.form not in REGRET_FORMS:
                raise ValueError(f'regret form must be one of {REGRET_FORMS}, '
                                 f'got {self.form!r}')
            if self.paths is None or np.ndim(self.paths) != 2 or len(self.paths) < 2:
                raise ValueError("method 'regret' needs paths: an (n >= 2, d) array")
            self.paths = np.asarray(self.paths, dtype=float)
            self.dim = self.paths.shape[1]
            self._psi = None
        else:
            if self.pool_a is None or self.pool_b is None:
                raise ValueError(f'method {self.method!r} needs pool_a and pool_b')
            self.pool_a = np.asarray(self.pool_a, dtype=float)
            self.pool_b = np.asarray(self.pool_b, dtype=float)
            if self.pool_a.shape != self.pool_b.shape or self.pool_a.ndim != 2:
                raise ValueError('pool_a and pool_b must be (n, d) arrays of the same shape')
            self.dim = self.pool_a.shape[1]
            self._psi = int(self.sense) * (self.pool_a - self.pool_b)
        self._rng = np.random.default_rng(self.seed)
        self._rows = np.empty((0, self.dim))
        self._same_rows = np.empty((0, self.dim))
        answers, self.history = list(self.history), []
        self.stuck_updates = 0
        self._samples = self._sample()
        self._last_estimate = self._samples.mean(axis=0)
        if not np.any(self._last_estimate):
            raise RuntimeError('the MH chain could not leave 0 under the prior alone')
        self._last_estimate = self._last_estimate / np.linalg.norm(self._last_estimate)
        self._pending: Optional[Query] = None
        for a in answers:
            self._apply(a)

    @property
    def iteration(self) -> int:
        return len(self.history)

    @property
    def samples(self) -> np.ndarray:
        return self._samples.copy()

    def _sample(self) -> np.ndarray:
        return mh_samples(self._rows, self.dim, self._rng, self.cone, self.settings,
                          same_rows=self._same_rows)

    def estimate(self) -> np.ndarray:
        """
        Return the normalised mean of the posterior samples.

        If the chain never left its start at 0 (every proposal rejected: a sharp likelihood
        seen from the origin), the mean is 0 and says nothing; the last informative estimate is
        kept instead and ``stuck_updates`` counts the event.
        """
        m = self._samples.mean(axis=0)
        n = np.linalg.norm(m)
        return m / n if n > 0 else self._last_estimate

    @property
    def open_regret(self) -> float:
        """Return NaN: an MH learner has no stopping figure (a session never stops it early)."""
        return float('nan')

    def select(self) -> Query:
        """Return the pair with the highest objective (lowest index on ties)."""
        if self._pending is None:
            qid = self.iteration + 1
            if self.method == 'regret':
                i, j, value, fb = sample_regret_pair(
                    self.paths, self._samples,
                    log_likelihood(self._samples, self._rows, self._same_rows),
                    self.sense, self.form)
                self._pending = Query(id=qid, i=i, j=j, value=value, fallback=fb)
                return self._pending
            if self.method == 'entropy':
                k, value = best_information_gain(self._psi, self._samples)
            else:
                score = volume_removal(self._psi, self._samples)
                k, value = int(np.argmax(score)), float(np.max(score))
            self._pending = Query(id=qid, i=k, j=k, value=value)
        return self._pending

    def query_features(self, q: Query) -> tuple[np.ndarray, np.ndarray]:
        if self.method == 'regret':
            return self.paths[q.i], self.paths[q.j]
        return self.pool_a[q.i], self.pool_b[q.i]

    def answer(self, query_id: int, choice: int) -> Answer:
        """Record the answer to the pending query (0 A, 1 B, 2 the same) and resample."""
        a = answer_for(self._pending, query_id, choice)
        self._apply(a)
        return a

    def _apply(self, a: Answer) -> None:
        n = len(self.paths) if self.method == 'regret' else len(self._psi)
        if not (0 <= a.i < n and 0 <= a.j < n):
            raise ValueError(f'answer {a.query_id} names pair ({a.i}, {a.j}), outside 0..{n - 1}')
        if self.method == 'regret':
            psi = int(self.sense) * (self.paths[a.i] - self.paths[a.j])
        else:
            psi = self._psi[a.i]
        if a.choice == 2:
            self._same_rows = np.vstack([self._same_rows, psi])
        else:
            self._rows = np.vstack([self._rows, psi if a.choice == 0 else -psi])
        self.history.append(a)
        self._samples = self._sample()
        m = self._samples.mean(axis=0)
        if np.any(m):
            self._last_estimate = m / np.linalg.norm(m)
        else:
            self.stuck_updates += 1
        self._pending = None
