"""
The paper's simulation protocol: many runs of its Algorithm 1 with a simulated user.

Every run ``r`` derives three independent random streams from ``(seed, r)``: the user's true
weights, the bank Ω, and the user's answers (plus one for the random selector). Anything that
reproduces a run (the ROS nodes included) uses ``run_streams`` to get the same numbers.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Callable, Optional, Sequence

import numpy as np
from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.derived_answers import derived_choice
from pref_learning_ros.core.learning import Learner, Query
from pref_learning_ros.core.lookahead import LookaheadLearner, VARIANTS
from pref_learning_ros.core.lookahead_model import STOP_TAUS
from pref_learning_ros.core.methods import (BANK_METHODS, DEFAULT_METHOD, LOOKAHEAD_METHODS,
                                            SAMPLE_METHODS)
from pref_learning_ros.core.metrics import (easiness, normalised_path_error, path_error,
                                            weight_error)
from pref_learning_ros.core.model import Path, utility
from pref_learning_ros.core.sample_learning import SampleLearner
from pref_learning_ros.core.users import make_choice_model, SimulatedUser
from pref_learning_ros.environments.base import Scenario
from pref_learning_ros.experiments.parallel import (current_executor, Executor, LocalExecutor,
                                                    SerialExecutor)

METRICS = ('path_error', 'weight_error', 'easiness', 'normalised_path_error', 'open_regret')


@dataclass(frozen=True)
class SimulationConfig:
    method: str = DEFAULT_METHOD
    runs: int = 200
    iterations: int = 10
    seed: int = 0
    bank_size: Optional[int] = None       # None: the scenario's learning.bank_size
    p: Optional[float] = None             # None: the scenario's learning.p
    form: str = 'excess'
    user_model: str = 'logistic'
    temperature: float = 1.0
    pair: Optional[int] = None            # None: run r uses start-goal pair r mod n_pairs


@dataclass(frozen=True)
class RunStreams:
    user: np.random.Generator
    bank: np.random.Generator
    answers: np.random.Generator
    selector_seed: int


def run_streams(seed: int, run: int) -> RunStreams:
    """Return the independent random streams of run ``run`` under base seed ``seed``."""
    ss = np.random.SeedSequence([int(seed), int(run)])
    user, bank, answers, sel = ss.spawn(4)
    return RunStreams(np.random.default_rng(user), np.random.default_rng(bank),
                      np.random.default_rng(answers), int(sel.generate_state(1)[0]))


def true_weights(scenario: Scenario, seed: int, run: int) -> np.ndarray:
    return scenario.weight_space.sample(run_streams(seed, run).user, 1)[0]


def build_bank(scenario: Scenario, pair: int, weights: np.ndarray) -> Bank:
    return Bank.build(weights, scenario.planner(pair).optimal_paths(weights), scenario.sense)


def query_pool(scenario: Scenario, pair: int, bank: Bank) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the candidate pairs of the sample-based methods as two feature arrays (A, B).

    A scenario may supply its own pool (Driver: random trajectory pairs, as EAL); otherwise
    the pool is every pair of distinct bank paths, as the paper did for Mobile.
    """
    return scenario.pair_pool(pair, bank)


def make_learner(scenario: Scenario, cfg: SimulationConfig, pair: int, bank: Bank, p: float,
                 seed: int):
    """
    Build the learner of ``cfg.method``: bank, MH sample or lookahead learner.

    A bank ``Learner``, an MH ``SampleLearner`` or a ``LookaheadLearner`` (one of
    ``lookahead.VARIANTS``).

    ``sample-regret`` asks pairs of the run's bank paths (the same trajectory set as
    ``regret``) but learns from MH samples like ``entropy``: only the acquisition differs from
    either.
    """
    if cfg.method in LOOKAHEAD_METHODS:
        return LookaheadLearner(bank, VARIANTS[cfg.method])
    space = scenario.weight_space
    cone = space.cone if space.kind == 'cone' else None
    if cfg.method == 'sample-regret':
        return SampleLearner(None, None, scenario.sense, method='regret', cone=cone, seed=seed,
                             paths=bank.features, form=cfg.form)
    if cfg.method in SAMPLE_METHODS:
        pool_a, pool_b = query_pool(scenario, pair, bank)
        return SampleLearner(pool_a, pool_b, scenario.sense, method=cfg.method, cone=cone,
                             seed=seed)
    return Learner(bank, p=p, form=cfg.form, method=cfg.method, seed=seed)


def query_paths(bank: Bank, learner, q: Query) -> tuple[Path, Path]:
    """
    Return the two paths (poses and features) that query ``q`` of ``learner`` shows.

    Bank and lookahead learners name bank weights, ``sample-regret`` names bank paths; a pool
    pair of Entropy or volume is shown as the bank paths with those features, or as a path
    without poses when the pool trajectory is not in the bank (Driver's random pool).
    """
    fa, fb = learner.query_features(q)
    if isinstance(learner, SampleLearner) and learner.method == 'regret':
        return bank.paths[q.i], bank.paths[q.j]
    if not isinstance(learner, SampleLearner):
        return bank.paths[bank.path_of[q.i]], bank.paths[bank.path_of[q.j]]
    feats = bank.features
    out = []
    for f in (fa, fb):
        hit = np.flatnonzero(np.all(np.isclose(feats, f, rtol=1e-9, atol=1e-12), axis=1))
        out.append(bank.paths[hit[0]] if hit.size else Path(np.empty((0, 3)), f))
    return out[0], out[1]


def worst_utility(scenario: Scenario, u_bank: np.ndarray, w_u: np.ndarray) -> float:
    """
    Return the worst utility the min-normalised path error divides by (``u* − u_min``).

    Over the scenario's look-up pool of random trajectories where it has one (Driver), and over
    the bank's paths in any case, so the error stays in [0, 1] for every path the learner shows.
    """
    worst = float(u_bank.min())
    pool = scenario.lookup_pool()
    if pool is not None:
        worst = min(worst, float(utility(pool.features, w_u, scenario.sense).min()))
    return worst


def picked_utility(learner, w_u: np.ndarray, sense) -> Optional[float]:
    """
    Return the true utility of the path the learner picked itself, or None if it picks none.

    A learner that picks a path (``LookaheadLearner.estimate_features``: the Bayes path of the
    bank) is scored on that path; the others on the planner's optimum for ``ŵ``
    (``optimal_utilities``).
    """
    pick = getattr(learner, 'estimate_features', None)
    return None if pick is None else float(utility(pick(), w_u, sense))


def optimal_utilities(planner, weights: np.ndarray, w_u: np.ndarray, sense) -> list[float]:
    """
    Return the true utility of ``P*(w)`` for each row of ``weights``, each as planned alone.

    The rows are planned in one batch where the planner says that changes no result
    (``batch_exact``: the Driver search is about 3× cheaper for ten weights at once), else one
    at a time.
    """
    paths = (planner.optimal_paths(weights) if planner.batch_exact
             else [planner.optimal_path(w) for w in weights])
    return [p.utility(w_u, sense) for p in paths]


def run_once(scenario: Scenario, cfg: SimulationConfig, run: int, derived: bool = False,
             indifference: float = 0.0
             ) -> dict[str, Any]:
    """
    One run of Algorithm 1; returns its record (true weights, pairs, answers, errors).

    ``derived``: draw each answer from (seed, run, query content) as the ROS simulated proxy
    does (``core.derived_answers``) instead of from the run's answer stream (the paper runs).
    ``indifference`` δ > 0 lets the simulated user answer "about the same" (``=``) when the two
    utilities differ by less than δ (issue 12); it is kept out of ``SimulationConfig`` so the
    reproduction's cache keys do not change. The estimates' optimal paths, which the errors
    need but which do not steer the run, are planned together after the last answer.
    """
    st = run_streams(cfg.seed, run)
    pair = cfg.pair if cfg.pair is not None else run % len(scenario.start_goal_pairs)
    planner = scenario.planner(pair)
    sense = scenario.sense
    n_bank = cfg.bank_size or scenario.bank_size
    p = cfg.p if cfg.p is not None else scenario.p

    w_u = scenario.weight_space.sample(st.user, 1)[0]
    bank = scenario.run_bank(pair, st.bank, n_bank)
    u_bank = utility(bank.features, w_u, sense)
    u_star = max(planner.optimal_path(w_u).utility(w_u, sense), float(u_bank.max()))
    u_min = worst_utility(scenario, u_bank, w_u)
    learner = make_learner(scenario, cfg, pair, bank, p, st.selector_seed)
    metrics = METRICS if cfg.method in BANK_METHODS + LOOKAHEAD_METHODS else METRICS[:-1]
    user = SimulatedUser(w_u, sense, make_choice_model(cfg.user_model, cfg.temperature, p),
                         st.answers, indifference)

    rec: dict[str, Any] = {'run': run, 'start_goal': pair, 'true_weights': w_u.tolist(),
                           'distinct_paths': bank.n_paths,
                           # the paper's raw optimum (c* or R*) is s·u*; ratios need it > 0
                           'optimum_nonpositive': bool(int(sense) * u_star <= 0),
                           'queries': [], 'answers': [], 'estimates': [], 'fallbacks': 0,
                           **{m: [] for m in metrics}}
    if hasattr(learner, 'exceed_probability'):     # P(path error > τ) per τ of STOP_TAUS
        rec['exceed'] = []
    u_est, w_hats = [], []
    for _ in range(cfg.iterations):
        q = learner.select()
        fa, fb = learner.query_features(q)
        choice = (derived_choice(user, cfg.seed, run, q.id, fa, fb) if derived
                  else user.choose(fa, fb))
        learner.answer(q.id, choice)
        w_hat = learner.estimate()
        u_est.append(picked_utility(learner, w_u, sense))
        w_hats.append(np.array(w_hat, dtype=float))     # planned after the run
        rec['queries'].append([q.i, q.j])
        rec['answers'].append('AB='[choice])
        rec['fallbacks'] += int(q.fallback)
        rec['easiness'].append(easiness(float(utility(fa, w_u, sense)),
                                        float(utility(fb, w_u, sense)), cfg.temperature))
        rec['weight_error'].append(weight_error(w_hat, w_u))
        rec['estimates'].append(w_hat.tolist())
        if 'open_regret' in rec:
            rec['open_regret'].append(learner.open_regret)
        if 'exceed' in rec:
            rec['exceed'].append([learner.exceed_probability(t) for t in STOP_TAUS])
    todo = [k for k, u in enumerate(u_est) if u is None]
    if todo:
        planned = optimal_utilities(planner, np.array([w_hats[k] for k in todo]), w_u, sense)
        for k, u in zip(todo, planned):
            u_est[k] = u
    rec['path_error'] = [path_error(u_k, u_star) for u_k in u_est]
    rec['normalised_path_error'] = [normalised_path_error(u_k, u_star, u_min) for u_k in u_est]
    rec['stuck_updates'] = int(getattr(learner, 'stuck_updates', 0))
    return rec


def summarise(records: list[dict[str, Any]], iterations: int) -> dict[str, Any]:
    """Per-iteration mean, median and quartiles of every metric over the runs."""
    out: dict[str, Any] = {'iterations': list(range(1, iterations + 1))}
    for m in (m for m in METRICS if m in records[0]):
        a = np.array([r[m] for r in records], dtype=float)          # (runs, K)
        q25, med, q75 = np.percentile(a, [25, 50, 75], axis=0)
        out[m] = {'mean': a.mean(axis=0).tolist(), 'median': med.tolist(),
                  'q25': q25.tolist(), 'q75': q75.tolist()}
    eas = np.array([r['easiness'] for r in records], dtype=float)
    out['easiness_mean'] = float(eas.mean())
    out['share_optimum_nonpositive'] = float(np.mean([r['optimum_nonpositive'] for r in records]))
    out['fallback_queries'] = int(sum(r['fallbacks'] for r in records))
    out['stuck_mh_updates'] = int(sum(r.get('stuck_updates', 0) for r in records))
    return out


def _worker(args: tuple[str, SimulationConfig, int]) -> dict[str, Any]:
    source, cfg, run = args
    return run_once(worker_scenario(source), cfg, run)


def worker_scenario(source: str) -> Scenario:
    """Load ``source`` once per worker process; later runs reuse it and its read-only pools."""
    from pref_learning_ros.environments.loading import load_scenario
    scen = _WORKER_CACHE.get(source)
    if scen is None:
        scen = _WORKER_CACHE[source] = load_scenario(source)
        scen.prepare()                   # load (never rebuild) the cached pools here, once
    return scen


_WORKER_CACHE: dict[str, Scenario] = {}


def run_records(scenario: Scenario, cfg: SimulationConfig, run_ids: Sequence[int],
                jobs: int = 1, progress: Optional[Callable[[int], None]] = None,
                executor: Optional[Executor] = None) -> list[dict[str, Any]]:
    """
    Run the given runs and return their records in ``run_ids`` order.

    Where: ``executor`` if given, else the one of an enclosing ``parallel.use_executor``
    block, else a local pool of ``jobs`` processes for this call only (``jobs > 1``), else
    this process. The records are the same wherever they run. A scenario built from a dict
    (no file to reload in a worker) always runs here.
    """
    run_ids = list(run_ids)
    scenario.prepare(jobs=jobs)          # Driver: build the cached banks once, not per worker
    ex = executor or current_executor()
    here = scenario.source == '<dict>' or len(run_ids) < 2 or isinstance(ex, SerialExecutor)
    if here or (ex is None and jobs <= 1):
        return SerialExecutor().run_all(lambda r: run_once(scenario, cfg, r), run_ids, progress)
    items = [(scenario.source, cfg, r) for r in run_ids]
    if ex is None:
        with LocalExecutor(jobs) as own:            # a pool for this call only
            return own.run_all(_worker, items, progress)
    ex.warm(worker_scenario, scenario.source)
    return ex.run_all(_worker, items, progress)


def simulate(scenario: Scenario, cfg: SimulationConfig, jobs: int = 1,
             progress: Optional[Callable[[int], None]] = None,
             executor: Optional[Executor] = None) -> dict[str, Any]:
    """Run ``cfg.runs`` runs (see ``run_records`` for where) and return the JSON-ready result."""
    if cfg.runs < 1 or cfg.iterations < 1:
        raise ValueError('runs and iterations must be >= 1')
    records = run_records(scenario, cfg, range(cfg.runs), jobs, progress, executor)
    return {'scenario': scenario.name, 'config': asdict(cfg),
            'summary': summarise(records, cfg.iterations), 'runs': records}
