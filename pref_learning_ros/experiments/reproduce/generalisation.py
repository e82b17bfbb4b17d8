"""
The generalisation experiment: whether a small training error predicts a small test error.

Each estimate is trained on one case and its optimal path is tested on others; the Pearson r
between training and test errors is reported (``analysis.correlations``). Mobile-S trains on
one start-goal pair and tests on the other two; Driver and Extended Driver train on the default
situation and test on five test cases that move the other car. The estimates are either noisy
copies of each user's weight (the protocol the paper leaves open: ``normalise(w_u + σz)``, σ
log-uniform in [0.01, 10], so the training weight errors span about 0-0.5) or the learners' own.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pref_learning_ros.core.metrics import path_error, weight_error
from pref_learning_ros.core.model import utility
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.environments.base import Scenario
from pref_learning_ros.experiments.reproduce.analysis import correlations
from pref_learning_ros.experiments.reproduce.config import GEN_PLANNER, ReproConfig

__all__ = ['driver_generalisation_plan', 'driver_generalisation_result', 'GEN_BLOCK',
           'generalisation_learned', 'generalisation_pairs', 'solve_block']


def _noisy_estimates(scen: Scenario, w_u: np.ndarray, rng: np.random.Generator,
                     n: int) -> np.ndarray:
    """
    Return ``n`` noisy estimates ``normalise(w_u + σ z)``, σ log-uniform in [1e-2, 1e1].

    Estimates outside the scenario's weight space are redrawn (the planner needs admissible
    weights), so the estimates follow the protocol's noise conditioned on admissibility.
    """
    out = np.empty((n, w_u.size))
    todo = np.arange(n)
    sigma = 10.0 ** rng.uniform(-2.0, 1.0, size=n)
    for _ in range(10_000):
        w = w_u + sigma[todo, None] * rng.standard_normal((todo.size, w_u.size))
        w /= np.linalg.norm(w, axis=1, keepdims=True)
        ok = scen.weight_space.contains(w)
        out[todo[ok]] = w[ok]
        todo = todo[~ok]
        if todo.size == 0:
            return out
    raise RuntimeError('could not draw admissible estimates')


def _pair_path_errors(scen: Scenario, pair: int, w_u: np.ndarray, est: np.ndarray
                      ) -> list[float]:
    """Path error, for user ``w_u``, of each estimate's optimal path on start–goal ``pair``."""
    planner = scen.planner(pair)
    u_star = planner.optimal_path(w_u).utility(w_u, scen.sense)
    u_est = utility(np.array([p.features for p in planner.optimal_paths(est)]), w_u, scen.sense)
    return [path_error(x, u_star) for x in u_est]


def generalisation_pairs(scen: Scenario, rc: ReproConfig) -> dict[str, Any]:
    """Train on one start–goal pair, test the same estimate on the others (Mobile protocol)."""
    rng = np.random.default_rng([rc.seed, 8])
    n_pairs = len(scen.start_goal_pairs)
    tw, tp, test = [], [], []
    for user in range(rc.gen_users):
        w_u = scen.weight_space.sample(rng, 1)[0]
        est = _noisy_estimates(scen, w_u, rng, rc.gen_estimates)
        errs = []
        for k in range(n_pairs):
            errs.append(_pair_path_errors(scen, k, w_u, est))
        errs = np.array(errs)                                        # (pairs, E)
        train = user % n_pairs
        tw.append([weight_error(e, w_u) for e in est])
        tp.append(errs[train])
        test.append(np.delete(errs, train, axis=0).T)                 # (E, pairs - 1)
    return correlations(np.array(tw), np.array(tp), np.array(test))


def generalisation_learned(scen: Scenario, records: list[dict[str, Any]]) -> dict[str, Any]:
    """
    Test the learner's own estimates on the other start–goal pairs.

    This is the Mobile protocol (each run uses start-goal pair ``r mod 3``; train there, test
    ``P*(ŵ)`` on the other two) applied to the learned estimates: every estimate ``ŵ_k`` of
    every run is trained on the run's pair, and its path error there is compared with the
    path error of ``P*(ŵ_k)`` planned on each other pair.
    """
    n_pairs = len(scen.start_goal_pairs)
    tw, tp, test = [], [], []
    for rec in records:
        w_u = np.array(rec['true_weights'])
        est = np.array(rec['estimates'])
        errs = []
        for k in range(n_pairs):
            if k != rec['start_goal']:
                errs.append(_pair_path_errors(scen, k, w_u, est))
        tw.append(rec['weight_error'])
        tp.append(rec['path_error'])
        test.append(np.array(errs).T)                                 # (K, pairs - 1)
    return correlations(np.array(tw), np.array(tp), np.array(test))


GEN_BLOCK = 10       # weights per generalisation solve task (a task is ~0.5-1 s of planning)


def driver_generalisation_plan(scen: Scenario, rc: ReproConfig
                               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """
    Return the Driver generalisation's users, estimates, owners and its six cases.

    ``gen_users`` users; each gets ``gen_estimates_driver`` estimates ``normalise(w_u + σz)``;
    the cases are the training scenario and its five test cases (the other car starts
    elsewhere; training normalisation kept). Every case solves ``[users; estimates]``.
    """
    rng = np.random.default_rng([rc.seed, 5])
    users = scen.weight_space.sample(rng, rc.gen_users)
    est = np.concatenate([_noisy_estimates(scen, w, rng, rc.gen_estimates_driver)
                          for w in users])                         # (U*E, d)
    owner = np.repeat(np.arange(rc.gen_users), rc.gen_estimates_driver)
    return users, est, owner, [scen.name] + [f'{scen.name}-t{k}' for k in range(1, 6)]


def driver_generalisation_result(users: np.ndarray, est: np.ndarray, owner: np.ndarray,
                                 features: list[np.ndarray]) -> dict[str, Any]:
    """Correlate training and test path errors from each case's optimal features."""
    n = users.shape[0]
    errs = []
    for feats in features:                   # one (users + estimates, d) array per case
        u_users = np.einsum('nd,nd->n', feats[:n], users)
        u_est = np.einsum('nd,nd->n', feats[n:], users[owner])
        errs.append([path_error(u, u_users[o]) for u, o in zip(u_est, owner)])
    errs = np.array(errs)                                          # (6, U*E)
    train_w = np.array([weight_error(e, users[o]) for e, o in zip(est, owner)])
    return correlations(train_w, errs[0], errs[1:].T)


def solve_block(case: str, weights: np.ndarray) -> np.ndarray:
    """Optimal controls of ``weights`` on the Driver case ``case`` with ``GEN_PLANNER``."""
    planner = _GEN_PLANNERS.get(case)
    if planner is None:                  # once per worker: the case's pool is read from cache
        from pref_learning_ros.environments.driver.planner import DriverPlanner
        sc = load_scenario(case)
        planner = _GEN_PLANNERS[case] = DriverPlanner(sc.env, sc.pool(), **GEN_PLANNER)
    return planner.optimal_controls_many(np.atleast_2d(weights))[0]   # together: cheaper


_GEN_PLANNERS: dict[str, Any] = {}
