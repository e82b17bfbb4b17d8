"""
The learner study of issue 12: every learner on the paper's protocol, the same users for all.

Runs ``simulation.run_once`` for (environment, method, user temperature, indifference δ) cells,
caches each cell's slim records in ``<out>/cache/`` (gitignored; a rerun is free), and writes
``<out>/results.json`` and ``<out>/report.md`` (tables in ``learner_tables``): the ablation
(T = 1, δ = 0), robustness (T = 0.3 and 3, not told to the learner), equal answers (δ > 0) and
the stopping rule of the default learner.
"""

from __future__ import annotations

from dataclasses import dataclass
import hashlib
import json
import os
from pathlib import Path as FsPath
import pickle
from typing import Any, Callable, Optional, Sequence

import numpy as np
from pref_learning_ros.core.methods import DEFAULT_METHOD, LOOKAHEAD_METHODS
from pref_learning_ros.environments.base import Scenario
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig

CACHE_VERSION = 1
KEEP = ('path_error', 'easiness', 'open_regret', 'answers')
BASELINES = ('entropy', 'regret', 'sample-regret')
ENVIRONMENTS = ('mobile-s', 'driver', 'extended-driver')
# the indifference band δ of the equal-answer study, in each environment's utility units
INDIFFERENCE = {'mobile-s': 5.0, 'driver': 0.1, 'extended-driver': 0.1}


@dataclass(frozen=True)
class Cell:
    """One experiment: ``runs`` runs of ``method`` on ``env`` with one kind of user."""

    env: str
    method: str
    temperature: float = 1.0
    indifference: float = 0.0
    runs: int = 200
    iterations: int = 10
    seed: int = 0

    @property
    def key(self) -> str:
        text = json.dumps([CACHE_VERSION, self.__dict__], sort_keys=True)
        return (f'{self.env}-{self.method}-T{self.temperature:g}-d{self.indifference:g}-'
                + hashlib.sha256(text.encode()).hexdigest()[:12])


def _slim(rec: dict[str, Any]) -> dict[str, Any]:
    return {k: rec[k] for k in KEEP if k in rec}


def _worker(args: tuple[str, Cell, int]) -> dict[str, Any]:
    from pref_learning_ros.environments.loading import load_scenario
    env, cell, run = args
    cfg = SimulationConfig(method=cell.method, runs=cell.runs, iterations=cell.iterations,
                           seed=cell.seed, temperature=cell.temperature)
    return _slim(run_once(load_scenario(env), cfg, run, indifference=cell.indifference))


def _memo_file(cache: Optional[FsPath], env: str) -> Optional[FsPath]:
    return None if cache is None else cache / f'planner-memo-{env}.pkl'


def save_planner_memo(scen: Scenario, cache: FsPath) -> None:
    """Merge this process's remembered optima into the cache file (shared by the shards)."""
    path = _memo_file(cache, scen.name)
    memo = dict(getattr(scen, '_path_memo', {}))
    if not memo:
        return
    try:
        memo = {**pickle.loads(path.read_bytes()), **memo}
    except (OSError, pickle.UnpicklingError, EOFError):
        pass
    cache.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f'.{os.getpid()}.tmp')
    tmp.write_bytes(pickle.dumps(memo))
    tmp.replace(path)


def memoise_banks(scen: Scenario, cache: Optional[FsPath] = None) -> Scenario:
    """
    Make ``scen.run_bank`` remember its banks, so the cells of one process plan each run once.

    The key is the pair, the size and the bank stream's state, so a run gets exactly the bank
    ``run_once`` would build; the stream is not advanced on a hit (``run_once`` uses it only
    for the bank). The planner's ``optimal_path`` is remembered by exact weights too (the true
    weights' optimum is the same in every cell of a run).
    """
    if getattr(scen, '_bank_memo', None) is not None:
        return scen
    build, memo = scen.run_bank, {}

    def run_bank(pair: int, rng: np.random.Generator, n: int):
        key = (pair, n, repr(rng.bit_generator.state))
        if key not in memo:
            memo[key] = build(pair, rng, n)
        return memo[key]

    scen.run_bank, scen._bank_memo = run_bank, memo
    planner_of, paths = scen.planner, {}
    path = _memo_file(cache, scen.name)
    if path is not None and path.exists():
        try:
            paths.update(pickle.loads(path.read_bytes()))
        except (OSError, pickle.UnpicklingError, EOFError):
            pass

    def planner(pair: int = 0):
        pl = planner_of(pair)
        if not getattr(pl, '_memo', False):            # the true weights' optimum, once per run
            plan_one = pl.optimal_path

            def optimal_path(w: np.ndarray):
                key = (pair, np.asarray(w, dtype=float).tobytes())
                if key not in paths:
                    paths[key] = plan_one(w)
                return paths[key]

            pl.optimal_path, pl._memo = optimal_path, True
        return pl

    scen.planner, scen._path_memo = planner, paths
    return scen


def cell_config(cell: Cell) -> SimulationConfig:
    """Return the ``simulate`` configuration of a cell (δ is passed to ``run_once`` apart)."""
    return SimulationConfig(method=cell.method, runs=cell.runs, iterations=cell.iterations,
                            seed=cell.seed, temperature=cell.temperature)


def reproduction_records(cache: FsPath, envs: Sequence[str], quick: bool = False
                         ) -> dict[tuple[str, SimulationConfig], list[dict[str, Any]]]:
    """
    Return the complete experiments in the reproduction's run cache, by (env, configuration).

    A study cell with the same configuration (T = 1, δ = 0: Entropy, Regret, sample-regret)
    is the same ``run_once`` calls on the same users, so its records are taken from there
    instead of being computed a second time (~1.5 CPU-hours on the Driver environments).
    """
    from pref_learning_ros.environments.loading import load_scenario
    from pref_learning_ros.experiments.reproduce.config import (ENVIRONMENTS as PAPER_ENVS,
                                                                FULL, QUICK)
    from pref_learning_ros.experiments.reproduce.schedule import plan_work
    if not cache.is_dir():
        return {}
    scens = {e: load_scenario(e) for e in envs if e in PAPER_ENVS}
    work = plan_work(QUICK if quick else FULL, scens, cache, ablations=True)
    return {(e.env, e.cfg): [e.records[r] for r in range(e.cfg.runs)]
            for e in work.experiments if len(e.records) == e.cfg.runs}


def _write_cell(path: FsPath, recs: list[dict[str, Any]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix('.tmp')
    tmp.write_text(json.dumps(recs))
    tmp.replace(path)


def cell_records(scen: Scenario, cell: Cell, cache: FsPath, jobs: int = 1,
                 log: Callable[[str], None] = print,
                 borrowed: Optional[list[dict[str, Any]]] = None) -> list[dict[str, Any]]:
    """
    Return the cell's slim records, from ``cache`` when a complete file is there.

    ``borrowed``: the full records of the same configuration from the reproduction
    (``reproduction_records``), slimmed and cached instead of computing the runs again.
    """
    path = cache / f'{cell.key}.json'
    if path.exists():
        try:
            recs = json.loads(path.read_text())
            if len(recs) == cell.runs:
                return recs
        except (OSError, ValueError):
            pass
    if borrowed is not None and cell.indifference == 0.0 and len(borrowed) == cell.runs:
        recs = [_slim(r) for r in borrowed]
        _write_cell(path, recs)
        log(f"[study] {cell.key}: {cell.runs} runs taken from the reproduction's cache")
        return recs
    cfg = cell_config(cell)
    scen.prepare(jobs=1)
    if jobs > 1:
        import multiprocessing as mp
        with mp.get_context('spawn').Pool(jobs) as pool:
            recs = pool.map(_worker, [(cell.env, cell, r) for r in range(cell.runs)],
                            chunksize=4)
    else:
        recs = [_slim(run_once(scen, cfg, r, indifference=cell.indifference))
                for r in range(cell.runs)]
    _write_cell(path, recs)
    log(f'[study] {cell.key}: {cell.runs} runs computed')
    return recs


# the lookahead variants in order of interest (the rest of LOOKAHEAD_METHODS come last)
FIRST_VARIANTS = (DEFAULT_METHOD, 'lookahead-told', 'lookahead-pmodel', 'bayes-regret',
                  'lookahead-ratio')
TOLD_ALL = 'lookahead-told-all'          # the issue's prototype, told the users' T = 1
WIDE = 'lookahead-wide'                  # the default: lookahead over more pairs, pruned kernel
PREVIOUS = 'lookahead'                   # the default before it (pairs of the top 30 paths)
ROBUST = tuple(dict.fromkeys((DEFAULT_METHOD, PREVIOUS, 'regret', 'entropy', TOLD_ALL)))


def _conditions(env: str) -> list[tuple[float, float]]:
    return [(0.3, 0.0), (3.0, 0.0), (1.0, INDIFFERENCE[env])]


# cells in order of value per CPU second (the machine is shared): the default learner on
# every user first, then the cheap variants, then the costly references (MH, Driver's Regret)
ORDER = [
    ('driver', ('lookahead-told', 'lookahead-nu0', 'lookahead-est-ratio', 'lookahead-ratio',
                'lookahead-told-est-ratio'), 'main'),
    ('mobile-s', DEFAULT_METHOD, 'main'), ('driver', DEFAULT_METHOD, 'main'),
    ('mobile-s', DEFAULT_METHOD, 'other'), ('mobile-s', 'regret', 'other'),
    ('driver', DEFAULT_METHOD, 'other'),
    ('mobile-s', TOLD_ALL, ('main', 'other')), ('driver', TOLD_ALL, ('main', 'other')),
    ('driver', PREVIOUS, ('main', 'other')), ('mobile-s', PREVIOUS, ('main', 'other')),
    ('extended-driver', PREVIOUS, 'main'),
    ('mobile-s', FIRST_VARIANTS, 'main'), ('driver', FIRST_VARIANTS, 'main'),
    ('mobile-s', 'entropy', 'other'), ('extended-driver', DEFAULT_METHOD, 'main'),
    ('mobile-s', 'sample-regret', 'main'), ('mobile-s', LOOKAHEAD_METHODS, 'main'),
    ('driver', LOOKAHEAD_METHODS, 'main'), ('driver', 'regret', 'main'),
    ('driver', 'regret', 'other'), ('extended-driver', 'regret', 'main'),
    ('extended-driver', 'sample-regret', 'main'), ('driver', 'sample-regret', 'main'),
    ('driver', 'entropy', 'main'), ('extended-driver', 'entropy', 'main'),
    ('driver', 'entropy', 'other'),
]


def _priority(c: Cell) -> tuple:
    """Return the cell's place in ``ORDER`` (unlisted cells last), then a stable tiebreak."""
    kind = 'main' if c.temperature == 1.0 and c.indifference == 0.0 else 'other'
    for k, (env, methods, which) in enumerate(ORDER):
        names = (methods,) if isinstance(methods, str) else methods
        kinds = (which,) if isinstance(which, str) else which
        if c.env == env and c.method in names and kind in kinds:
            return (k, c.temperature, c.indifference)
    return (len(ORDER), c.env, c.method)


def plan(envs: Sequence[str], methods: Optional[Sequence[str]] = None,
         runs: int = 200) -> list[Cell]:
    """
    Return the study's cells in order of value, cheapest environment first.

    Mobile-S's whole study, then Driver's default learner, its Regret, robustness and equal
    answers, then the other variants, Driver's MH cells (the costliest) and Extended Driver.
    Equal answers on Driver are studied with the default learner only (Entropy's and
    Regret's cells there would cost ~25 CPU-min more).
    """
    names = list(methods) if methods else list(BASELINES + LOOKAHEAD_METHODS)
    cells: list[Cell] = []
    for env in (e for e in ENVIRONMENTS if e in envs):
        if env == 'extended-driver':
            cells += [Cell(env, m, runs=runs) for m in
                      (methods or dict.fromkeys((DEFAULT_METHOD, PREVIOUS, 'regret',
                                                 'sample-regret', 'entropy')))]
            continue
        cells += [Cell(env, m, runs=runs) for m in names]
        cells += [Cell(env, m, temperature=t, indifference=d, runs=runs)
                  for t, d in _conditions(env) for m in ROBUST
                  if d == 0.0 or env == 'mobile-s' or m in (DEFAULT_METHOD, PREVIOUS)]
    return sorted(cells, key=_priority)


def run_study(envs: Sequence[str], out: FsPath, jobs: int = 1, runs: int = 200,
              methods: Optional[Sequence[str]] = None, only_cached: bool = False,
              log: Callable[[str], None] = print, shard: tuple[int, int] = (0, 1),
              reproduction: Optional[FsPath] = None) -> dict[str, Any]:
    """
    Compute (or load) every cell and write ``results.json`` and ``report.md`` to ``out``.

    ``shard = (k, n)`` computes only the cells at plan positions ``≡ k (mod n)`` (the others
    are read from the cache if there), so n processes can share the work. ``reproduction``
    (the reproduction's ``results.json``) adds its per-method figures as reference rows, with
    those of the ``ablations.json`` beside it.
    """
    from pref_learning_ros.environments.loading import load_scenario
    from pref_learning_ros.experiments.learner_tables import render_report, summarise_cell
    cache = out / 'cache'
    results: dict[str, Any] = {'default_method': DEFAULT_METHOD, 'runs': runs,
                               'indifference': INDIFFERENCE, 'cells': []}
    scenarios: dict[str, Scenario] = {}
    shared = {} if reproduction is None else reproduction_records(reproduction.parent / 'cache',
                                                                  envs)
    for pos, cell in enumerate(plan(envs, methods, runs)):
        mine = pos % shard[1] == shard[0] and not only_cached
        borrowed = shared.get((cell.env, cell_config(cell)))
        if not mine and borrowed is None and not (cache / f'{cell.key}.json').exists():
            log(f'[study] {cell.key}: not cached, skipped')
            continue
        scen = scenarios.get(cell.env) or scenarios.setdefault(
            cell.env, memoise_banks(load_scenario(cell.env), cache))
        recs = cell_records(scen, cell, cache, jobs, log, borrowed)
        if mine:
            save_planner_memo(scen, cache)
        results['cells'].append({**cell.__dict__, **summarise_cell(recs)})
    out.mkdir(parents=True, exist_ok=True)
    from pref_learning_ros.experiments.learner_tables import add_tests, reproduction_rows
    if reproduction is not None and reproduction.exists():
        abl = reproduction.with_name('ablations.json')
        results['reproduction'] = reproduction_rows(
            json.loads(reproduction.read_text()),
            json.loads(abl.read_text()) if abl.exists() else None)
    add_tests(results, cache, plan(envs, methods, runs))
    (out / 'results.json').write_text(json.dumps(results, indent=1))
    (out / 'report.md').write_text(render_report(results))
    return results
