"""
Learning from pairwise answers: the p-model posterior over Ω and the query selectors.

* ``log_posterior``: the paper's p-model (eqs. 5–7), uniform prior over Ω. Each answer is right
  with probability ``p``; a weight is consistent with an answer when the preferred path's
  utility is at least the other's (ties count as consistent).
* ``select_max_regret``: probabilistic maximum symmetric regret, the paper's eqs. 12–13,
  ``argmax_{i,j} π(w_i) π(w_j) [r(w_i, w_j) + r(w_j, w_i)]`` over pairs of Ω with distinct paths,
  computed in row blocks so memory stays bounded for large banks.
* ``Learner``: the whole learning state, which follows from Ω and the answer history alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import logging
from typing import Optional, Sequence

import numpy as np
from pref_learning_ros.core.bank import Bank, REGRET_FORMS
from pref_learning_ros.core.methods import BANK_METHODS
from pref_learning_ros.core.model import Sense, utility
from pref_learning_ros.core.queries import (Answer, answer_for, NoQueryError, Query,  # noqa: F401
                                            RowAnswer)

log = logging.getLogger(__name__)

METHODS = BANK_METHODS      # the selectors this learner serves
_SMALL_BANK = 2048            # banks up to this size keep their pair-regret matrix in memory


def consistent(weights: np.ndarray, preferred: np.ndarray, other: np.ndarray, sense: Sense,
               ) -> np.ndarray:
    """Return the (k, N) mask: is weight ``j`` consistent with answer ``k``, u(pref) ≥ u(other)."""
    a = int(sense) * (np.atleast_2d(preferred) - np.atleast_2d(other))    # (k, d)
    margin = a @ np.atleast_2d(weights).T                                  # (k, N)
    tol = 1e-12 * np.linalg.norm(a, axis=1, keepdims=True) * np.linalg.norm(weights, axis=1)
    return margin >= -tol


def same_agrees(weights: np.ndarray, path_a: np.ndarray, path_b: np.ndarray, sense: Sense,
                rel: float = 0.05) -> np.ndarray:
    """
    Return the (k, N) mask: does weight ``j`` agree with "about the same" answer ``k``.

    It agrees when ``|u(A) − u(B)| ≤ rel · max(|u(A)|, |u(B)|)``: the p-model has no utility
    scale, so its indifference band is relative (issue 12).
    """
    ua = utility(np.atleast_2d(path_a), weights, sense)                     # (k, N)
    ub = utility(np.atleast_2d(path_b), weights, sense)
    return np.abs(ua - ub) <= rel * np.maximum(np.abs(ua), np.abs(ub))


def log_posterior(weights: np.ndarray, preferred: np.ndarray, other: np.ndarray,
                  sense: Sense, p: float, same: Optional[tuple[np.ndarray, np.ndarray]] = None,
                  rel: float = 0.05) -> np.ndarray:
    """
    Unnormalised log posterior over Ω under the p-model, uniform prior (paper eqs. 6–7).

    ``log π(w) = n_consistent · log p + n_inconsistent · log(1 − p)``. With ``p = 1`` (the
    deterministic learner) this is the limit p → 1: the weights with the fewest violated
    answers get log-mass 0 and all others −∞, so a noisy answer never empties the belief.
    ``same`` optionally holds the (A, B) feature rows of "about the same" answers, consistent
    with ``w`` as ``same_agrees`` says.
    """
    n = np.atleast_2d(weights).shape[0]
    violations, total = np.zeros(n, dtype=int), 0
    if np.asarray(preferred).size:
        ok = consistent(weights, preferred, other, sense)
        violations, total = (~ok).sum(axis=0), ok.shape[0]
    if same is not None and np.asarray(same[0]).size:
        agree = same_agrees(weights, same[0], same[1], sense, rel)
        violations, total = violations + (~agree).sum(axis=0), total + agree.shape[0]
    if total == 0:
        return np.zeros(n)
    return log_posterior_from_violations(violations, total, p)


def log_posterior_from_violations(violations: np.ndarray, n_answers: int, p: float
                                  ) -> np.ndarray:
    """
    Return the p-model log posterior from each weight's count of violated answers.

    The sufficient statistic of ``log_posterior``: ``Learner`` keeps these counts and adds one
    answer's violations at a time (O(N) per answer), so its belief never recomputes the history.
    """
    violations = np.asarray(violations)
    if n_answers == 0:
        return np.zeros(violations.shape[0])
    if p >= 1.0:
        return np.where(violations == violations.min(), 0.0, -np.inf)
    return (n_answers - violations) * np.log(p) + violations * np.log1p(-p)


def normalised(log_post: np.ndarray) -> np.ndarray:
    """Posterior probabilities from log masses (max-shifted, sums to 1)."""
    w = np.exp(log_post - np.max(log_post))
    return w / w.sum()


def posterior_mean(weights: np.ndarray, log_post: np.ndarray) -> np.ndarray:
    """Return the estimate ŵ = Σ π(w_j) w_j / Σ π(w_j) (paper Alg. 1, line 11)."""
    return normalised(log_post) @ weights


@dataclass(frozen=True)
class Selection:
    """A chosen pair of bank weights ``(i, j)``, ``i < j``, with distinct paths."""

    i: int
    j: int
    value: float             # objective at the pair, with π scaled so that max π = 1
    fallback: bool = False   # all plausible weights shared one path; see select_max_regret


def _pair_valid(path_rows: np.ndarray, path_cols: np.ndarray, rows: np.ndarray,
                cols: np.ndarray, form: str) -> np.ndarray:
    upper = cols[None, :] > rows[:, None]
    if form == 'literal':
        return upper
    return upper & (path_rows[:, None] != path_cols[None, :])


def pair_regret(bank: Bank, form: str = 'excess') -> np.ndarray:
    """Symmetric regret ``S[i, j] = r(w_i, w_j) + r(w_j, w_i)`` over Ω, (N, N)."""
    r = bank.path_regret(form)[bank.path_of]          # r[i, j] = r(w_i, w_j)
    return r + r.T


def select_max_regret(bank: Bank, log_post: np.ndarray, form: str = 'excess',
                      block: Optional[int] = None, symmetric: Optional[np.ndarray] = None
                      ) -> Selection:
    """
    Probabilistic maximum symmetric regret over Ω (paper eq. 13).

    Pairs are ``i < j``; in the excess form pairs whose paths are identical are masked (they
    carry no information), in the literal form only ``i = j`` is. Ties go to the lowest flat
    index. If every admissible pair scores 0 (all plausible weights share one path), the
    highest-regret admissible pair is returned with ``fallback=True`` and a log line.
    ``symmetric`` may pass a precomputed ``pair_regret`` to skip rebuilding it. ``block`` rows
    are scored at a time (default: about 2²⁰ pair entries per block, a few MiB per array).

    Large banks are first pruned exactly: the best pair among the weights of highest bound
    gives a floor ``v₀``, and a weight whose bound ``π_i·max_j π_j (c_i + c_j)`` (``c``: the
    largest regret any path has for a weight) is below ``v₀`` can be in no better pair, so only
    the others are scanned; values and tie-breaks are those of the full scan.
    """
    if form not in REGRET_FORMS:
        raise ValueError(f'regret form must be one of {REGRET_FORMS}, got {form!r}')
    n = bank.size
    if bank.n_paths < 2:
        raise NoQueryError('every weight in the bank has the same optimal path')
    block = block or max(32, (1 << 20) // n)
    pi = np.exp(log_post - np.max(log_post))
    po = bank.path_of
    r_paths = None if symmetric is not None else bank.path_regret(form)     # (P, N)
    if r_paths is not None:
        sub = _plausible_subset(pi, po, r_paths, form)
        if sub is not None:
            best_v, best_ij, _ = _scan_pairs(pi, po, r_paths, None, form, sub, block, False)
            if best_v > 0.0:
                return Selection(*best_ij, value=best_v)
    best_v, best_ij, top = _scan_pairs(pi, po, r_paths, symmetric, form, np.arange(n), block,
                                       True)
    if best_ij[0] < 0:
        raise NoQueryError('no admissible pair in the bank')
    if best_v > 0.0:
        return Selection(*best_ij, value=best_v)
    log.info('all plausible weights share one optimal path; asking the highest-regret '
             'distinct pair instead')
    return Selection(*top, value=0.0, fallback=True)


_SEED = 256          # the most plausible weights whose best pair sets the pruning floor


def _plausible_subset(pi: np.ndarray, po: np.ndarray, r_paths: np.ndarray, form: str
                      ) -> Optional[np.ndarray]:
    """Return the sorted weights that can be in a pair above the seed's best, or None."""
    n = pi.size
    if n <= 2 * _SEED:
        return None
    c = r_paths.max(axis=0)                                       # (N,)
    u = pi * (np.where(c >= 0, c * pi.max(), c * pi.min()) + np.max(pi * c))
    seed = np.sort(np.argpartition(-u, _SEED - 1)[:_SEED])       # the highest bounds
    v0 = _scan_pairs(pi, po, r_paths, None, form, seed, _SEED, False)[0]
    if not v0 > 0.0:
        return None
    sub = np.union1d(np.flatnonzero(u >= v0 * (1.0 - 1e-9)), seed)
    return sub if sub.size < n // 2 else None


def _scan_pairs(pi: np.ndarray, po: np.ndarray, r_paths: Optional[np.ndarray],
                symmetric: Optional[np.ndarray], form: str, idx: np.ndarray, block: int,
                unweighted: bool) -> tuple[float, tuple[int, int], tuple[int, int]]:
    """
    Scan the pairs ``idx[a] < idx[b]`` in row blocks (``idx`` sorted; all of Ω with ``symmetric``).

    Returns the best weighted objective with its pair, and (if ``unweighted``, while the
    weighted best is still ≤ 0) the pair of highest plain regret for the fallback.
    """
    best_v, best_ij = -np.inf, (-1, -1)
    top_s, top_ij = -np.inf, (-1, -1)
    full = idx.size == pi.size
    for lo in range(0, idx.size, block):
        hi = min(lo + block, idx.size)
        rows, cols = idx[lo:hi], idx[lo:]
        if symmetric is not None:
            s = symmetric[rows[0]:rows[-1] + 1, rows[0]:]
        elif full:                             # r(w_i, w_j) + r(w_j, w_i) over slices
            s = r_paths[po[rows], rows[0]:] + r_paths[:, rows[0]:rows[-1] + 1][po[cols]].T
        else:                                  # the same entries, gathered
            s = r_paths[po[rows]][:, cols] + np.ascontiguousarray(r_paths[:, rows].T)[:, po[cols]]
        valid = _pair_valid(po[rows], po[cols], rows, cols, form)
        obj = np.where(valid, (pi[rows, None] * pi[None, cols]) * s, -np.inf)
        k = int(np.argmax(obj))
        if obj.flat[k] > best_v:
            best_v, best_ij = float(obj.flat[k]), (int(rows[k // obj.shape[1]]),
                                                   int(cols[k % obj.shape[1]]))
        if unweighted and best_v <= 0.0:
            sm = np.where(valid, s, -np.inf)
            k = int(np.argmax(sm))
            if sm.flat[k] > top_s:
                top_s, top_ij = float(sm.flat[k]), (int(rows[k // sm.shape[1]]),
                                                    int(cols[k % sm.shape[1]]))
    return best_v, best_ij, top_ij


def select_random(bank: Bank, rng: np.random.Generator) -> Selection:
    """Draw a uniformly random pair of Ω weights whose optimal paths differ (the baseline)."""
    if bank.n_paths < 2:
        raise NoQueryError('every weight in the bank has the same optimal path')
    for _ in range(10_000):
        i, j = rng.choice(bank.size, size=2, replace=False)
        if bank.path_of[i] != bank.path_of[j]:
            return Selection(int(min(i, j)), int(max(i, j)), value=float('nan'))
    raise NoQueryError('could not draw a pair with distinct paths')


@dataclass
class Learner:
    """
    The learning state: Ω, the answers so far, and the selector settings.

    ``method`` is ``regret`` (probabilistic maximum regret with the p-model), ``deterministic``
    (maximum regret over the feasible set F: the p = 1 limit) or ``random`` (random distinct
    pairs, p-model belief). Everything else (posterior, estimate, next query) is derived from
    ``bank``, ``carried`` and ``history``, so ``Learner.replay`` rebuilds an identical learner.
    ``carried`` holds answers given on other banks of the same weights, as feature rows
    (``queries.RowAnswer``, see ``carry``); they count like answers but are not ``history``.
    """

    bank: Bank
    p: float = 0.85
    form: str = 'excess'
    method: str = 'regret'
    seed: Optional[int] = None
    history: list[Answer] = field(default_factory=list)
    carried: Sequence[RowAnswer] = ()

    def __post_init__(self) -> None:
        self.carried = tuple(self.carried)
        if self.method not in METHODS:
            raise ValueError(f'method must be one of {METHODS}, got {self.method!r}')
        if self.form not in REGRET_FORMS:
            raise ValueError(f'regret form must be one of {REGRET_FORMS}, got {self.form!r}')
        if not 0.5 < self.p <= 1.0:
            raise ValueError(f'p must be in (0.5, 1], got {self.p}')
        self._p_eff = 1.0 if self.method == 'deterministic' else self.p
        self._rng = np.random.default_rng(self.seed)
        self._symmetric = (pair_regret(self.bank, self.form)
                           if self.method != 'random' and self.bank.size <= _SMALL_BANK else None)
        self._feats = self.bank.features
        self._violations = np.zeros(self.bank.size, dtype=np.int64)   # per weight, see _apply
        self._log_post = np.zeros(self.bank.size)
        self._pending: Optional[Query] = None
        answers, self.history = list(self.history), []
        for r in self.carried:
            self._count(r.a, r.b, r.choice)
        self._update()
        for a in answers:
            if self.method == 'random':
                self.select()          # replay the selector's random draws too
            self._apply(a)

    @classmethod
    def replay(cls, bank: Bank, history: Sequence[Answer], **settings) -> 'Learner':
        return cls(bank=bank, history=list(history), **settings)

    def replayed(self, history: Sequence[Answer]) -> 'Learner':
        """Return a fresh learner with these settings that has replayed ``history``."""
        return Learner.replay(self.bank, history, p=self.p, form=self.form, method=self.method,
                              seed=self.seed, carried=self.carried)

    # -- belief -------------------------------------------------------------------------------
    @property
    def iteration(self) -> int:
        return len(self.history)

    @property
    def log_posterior(self) -> np.ndarray:
        return self._log_post.copy()

    @property
    def posterior(self) -> np.ndarray:
        return normalised(self._log_post)

    def estimate(self) -> np.ndarray:
        """Return the posterior-mean weight ŵ."""
        return posterior_mean(self.bank.weights, self._log_post)

    # -- questions ----------------------------------------------------------------------------
    def select(self) -> Query:
        """Return the next query (the same object until it is answered)."""
        if self._pending is None:
            if self.method == 'random':
                s = select_random(self.bank, self._rng)
            else:
                s = select_max_regret(self.bank, self._log_post, self.form,
                                      symmetric=self._symmetric)
            self._pending = Query(id=self.iteration + 1, i=s.i, j=s.j, value=s.value,
                                  fallback=s.fallback)
        return self._pending

    def query_features(self, q: Query) -> tuple[np.ndarray, np.ndarray]:
        """Return the feature rows of the query's path A and path B."""
        po = self.bank.path_of
        return self._feats[po[q.i]], self._feats[po[q.j]]

    @property
    def open_regret(self) -> float:
        """
        Return the largest posterior-weighted symmetric regret still open (stopping figure).

        ``max_{i,j} π̃_i π̃_j S_ij`` with π̃ scaled so the most plausible weight has 1: the worst
        regret between two paths the learner still finds plausible. 0 means all plausible
        weights agree on one path; more questions then stop paying off.
        """
        if self.bank.n_paths < 2:
            return 0.0
        if self.method == 'random':
            s = select_max_regret(self.bank, self._log_post, self.form)
            return 0.0 if s.fallback else s.value
        q = self.select()
        return 0.0 if q.fallback else q.value

    def should_stop(self, threshold: float) -> bool:
        return self.open_regret <= threshold

    def answer(self, query_id: int, choice: int) -> Answer:
        """
        Record the answer to the pending query: ``choice`` 0 prefers A, 1 prefers B.

        Raises ``ValueError`` (and changes nothing) for an unknown query or a bad choice.
        """
        a = answer_for(self._pending, query_id, choice)
        self._apply(a)
        return a

    def _apply(self, a: Answer) -> None:
        if (not (0 <= a.i < self.bank.size and 0 <= a.j < self.bank.size)
                or a.choice not in (0, 1, 2)):
            raise ValueError(f'answer {a} does not fit this bank')
        self._count(self._feats[self.bank.path_of[a.i]], self._feats[self.bank.path_of[a.j]],
                    a.choice)
        self.history.append(a)
        self._update()

    def _count(self, fa: np.ndarray, fb: np.ndarray, choice: int) -> None:
        # incremental: only the new answer's consistency is computed (O(N)); the counts give
        # exactly what ``log_posterior`` over the whole history gives (test_learning checks)
        if choice == 2:                    # about the same: agrees within the relative band
            ok = same_agrees(self.bank.weights, fa, fb, self.bank.sense)[0]
        else:
            pref, other = (fa, fb) if choice == 0 else (fb, fa)
            ok = consistent(self.bank.weights, pref, other, self.bank.sense)[0]
        self._violations += ~ok

    def _update(self) -> None:
        self._log_post = log_posterior_from_violations(
            self._violations, len(self.carried) + len(self.history), self._p_eff)
        self._pending = None
