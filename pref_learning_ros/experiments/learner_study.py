"""
The learner study (issues 12 and 23): the default learner against the references, every user.

The default learner runs against the paper's Regret, Entropy and sample-regret under every
simulated user the project ships, the same users for all.

Runs ``simulation.run_once`` for (environment, method, user) cells, caches each cell's slim
records in ``<out>/cache/`` (gitignored; a rerun is free), and writes ``<out>/results.json`` and
``<out>/report.md`` (tables in ``learner_tables``). The users (``USERS``) are logistic at
T = 0.3, 1 and 3, p-step at p = 0.85 and 0.7, deterministic, and logistic T = 1 answering
"about the same" when the utilities differ by less than the environment's δ; none is told to
the default learner. The study's own lookahead variants (``methods.STUDY_METHODS``) are an
ablation on the logistic T = 1 user, computed when asked (``variants=True``).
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
from pref_learning_ros.core.methods import DEFAULT_METHOD, STUDY_METHODS
from pref_learning_ros.environments.base import Scenario
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig

CACHE_VERSION = 2
KEEP = ('path_error', 'easiness', 'open_regret', 'exceed', 'answers')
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
    user_model: str = 'logistic'
    p: Optional[float] = None             # the p-step user's p (and the Regret learner's)

    @property
    def user(self) -> str:
        """Return the user's label: ``logistic T=1``, ``pstep p=0.85``, ``same δ=5`` …."""
        if self.indifference > 0:
            return f'same δ={self.indifference:g}'
        if self.user_model == 'logistic':
            return f'logistic T={self.temperature:g}'
        if self.user_model == 'pstep':
            return f'pstep p={self.p:g}'
        return self.user_model

    @property
    def key(self) -> str:
        from pref_learning_ros.core.lookahead import VARIANTS     # a changed setting: new key
        text = json.dumps([CACHE_VERSION, self.__dict__, repr(VARIANTS.get(self.method))],
                          sort_keys=True)
        return (f'{self.env}-{self.method}-{self.user.replace(" ", "-")}-'
                + hashlib.sha256(text.encode()).hexdigest()[:12])


def _slim(rec: dict[str, Any]) -> dict[str, Any]:
    return {k: rec[k] for k in KEEP if k in rec}


def _worker(args: tuple[str, Cell, int]) -> dict[str, Any]:
    from pref_learning_ros.environments.loading import load_scenario
    env, cell, run = args
    return _slim(run_once(load_scenario(env), cell_config(cell), run,
                          indifference=cell.indifference))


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
                            seed=cell.seed, temperature=cell.temperature,
                            user_model=cell.user_model, p=cell.p)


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


def users(env: str) -> list[dict[str, Any]]:
    """Return the study's simulated users on ``env``, as ``Cell`` fields (module docstring)."""
    return [{'temperature': 0.3}, {'temperature': 1.0}, {'temperature': 3.0},
            {'user_model': 'pstep', 'p': 0.85}, {'user_model': 'pstep', 'p': 0.7},
            {'user_model': 'deterministic'}, {'indifference': INDIFFERENCE[env]}]


# methods in order of value per CPU second (the machine is shared): the default first, the MH
# learners (Entropy costs ~4x the others on Mobile-S, far more on Driver) last
METHOD_ORDER = (DEFAULT_METHOD, 'regret', 'sample-regret', 'entropy')


def _priority(c: Cell) -> tuple:
    """Cheapest environment first; in it the default, Regret, sample-regret, Entropy, variants."""
    env = ENVIRONMENTS.index(c.env) if c.env in ENVIRONMENTS else len(ENVIRONMENTS)
    rank = METHOD_ORDER.index(c.method) if c.method in METHOD_ORDER else len(METHOD_ORDER)
    return (env, rank, c.user_model, c.temperature, c.p or 0.0, c.indifference, c.method)


def plan(envs: Sequence[str], methods: Optional[Sequence[str]] = None, runs: int = 200,
         variants: bool = False, only_users: Optional[Sequence[str]] = None) -> list[Cell]:
    """
    Return the study's cells in order of value: every user × method, environment by environment.

    ``methods`` defaults to the default learner, Regret, sample-regret and Entropy; with
    ``variants`` the study's lookahead variants (``STUDY_METHODS``) are added on the logistic
    T = 1 user (the ablation of ``docs/learners.md``). ``only_users``: these user labels
    (``Cell.user``, e.g. ``pstep p=0.85``) only.
    """
    names = list(dict.fromkeys(methods or METHOD_ORDER))
    cells: list[Cell] = []
    for env in (e for e in ENVIRONMENTS if e in envs):
        cells += [Cell(env, m, runs=runs, **u) for u in users(env) for m in names]
        if variants:
            cells += [Cell(env, m, runs=runs) for m in STUDY_METHODS if m not in names]
    if only_users:
        cells = [c for c in cells if c.user in only_users]
    return sorted(cells, key=_priority)


def run_study(envs: Sequence[str], out: FsPath, jobs: int = 1, runs: int = 200,
              methods: Optional[Sequence[str]] = None, only_cached: bool = False,
              log: Callable[[str], None] = print, shard: tuple[int, int] = (0, 1),
              reproduction: Optional[FsPath] = None, variants: bool = False,
              only_users: Optional[Sequence[str]] = None) -> dict[str, Any]:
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
    cells = plan(envs, methods, runs, variants, only_users)
    for pos, cell in enumerate(cells):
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
        results['cells'].append({**cell.__dict__, 'user': cell.user, **summarise_cell(recs)})
    out.mkdir(parents=True, exist_ok=True)
    from pref_learning_ros.experiments.learner_tables import add_tests, reproduction_rows
    if reproduction is not None and reproduction.exists():
        abl = reproduction.with_name('ablations.json')
        results['reproduction'] = reproduction_rows(
            json.loads(reproduction.read_text()),
            json.loads(abl.read_text()) if abl.exists() else None)
    add_tests(results, cache, cells)
    (out / 'results.json').write_text(json.dumps(results, indent=1))
    (out / 'report.md').write_text(render_report(results))
    return results
