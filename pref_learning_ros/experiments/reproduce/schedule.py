"""
The reproduction's work list: every run and solve of every experiment, scheduled as one.

``plan_work`` lists, for each environment, its learning experiments (one per method and
ablation, in chunks of ``ReproConfig.chunk`` runs cached as JSON) and, on Driver and Extended
Driver, the generalisation solves; whatever the cache already holds is read back. ``run_work``
sends every task still to do to one executor in a single stream, **longest first** by the
estimated CPU seconds (so the last minutes are not one slow Entropy chunk on one core while
the other waits), writes each chunk's file the moment its last run finishes (an interrupted
reproduction resumes from there), and moves one progress bar per experiment.

Each run's record carries the CPU seconds it took (``seconds``), measured in the worker and
stored in the chunk file, so the timings in ``results.json`` are the same whether a chunk was
computed now or read back, and a reproduction served from the cache writes the same file.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path as FsPath
import time
from typing import Any, Callable, Optional

import numpy as np
from pref_learning_ros.cache import read_json, release_mapped, write_json
from pref_learning_ros.environments.base import Scenario
from pref_learning_ros.experiments.parallel import Executor
from pref_learning_ros.experiments.reproduce.config import (ABLATIONS, CACHE_VERSION,
                                                            DRIVER_ENVS, GEN_PLANNER, METHODS,
                                                            ReproConfig, RUN_SECONDS,
                                                            SOLVE_SECONDS)
from pref_learning_ros.experiments.reproduce.generalisation import (driver_generalisation_plan,
                                                                    GEN_BLOCK, solve_block)
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig, worker_scenario

__all__ = ['Experiment', 'Generalisation', 'plan_work', 'plan_table', 'run_work', 'Work']

Bar = Callable[[int, str], tuple[Optional[Callable], Callable]]
Records = list[dict[str, Any]]


def source_key(scen: Scenario) -> str:
    """Return the scenario's part of a cache key: its name and file, relative to the package."""
    try:
        rel = FsPath(scen.source).resolve().relative_to(FsPath(__file__).resolve().parents[3])
        return f'{scen.name}:{rel.as_posix()}'
    except ValueError:                  # a scenario file outside the package: keep its path
        return f'{scen.name}:{scen.source}'


@dataclass
class Experiment:
    """One (environment, method) learning experiment: its runs, in cached chunks."""

    env: str
    label: str
    scen: Scenario
    cfg: SimulationConfig
    chunks: list[list[int]]
    records: dict[int, dict[str, Any]] = field(default_factory=dict)     # run -> record

    @property
    def name(self) -> str:
        return f'{self.env}/{self.label}'

    def parts(self, ids: list[int]) -> tuple:
        return (CACHE_VERSION, asdict(self.cfg), source_key(self.scen), ids)

    def cache_name(self) -> str:
        return f'{self.scen.name}-{self.cfg.method}'

    def ordered(self) -> Records:
        """Return the records in run order (every run must be done)."""
        return [self.records[r] for ids in self.chunks for r in ids]

    def run_cost(self) -> float:
        """Return the estimated CPU seconds of one run: measured if any are, else the table."""
        done = [r['seconds'] for r in self.records.values() if 'seconds' in r]
        if done:
            return float(np.median(done))
        base = RUN_SECONDS.get((self.env, self.label), 1.0)
        return base * self.cfg.iterations / 10


@dataclass
class Generalisation:
    """The Driver generalisation of one environment: six cases × (users + estimates) solves."""

    env: str
    scen: Scenario
    parts: tuple
    users: np.ndarray
    est: np.ndarray
    owner: np.ndarray
    cases: list[str]
    blocks: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)   # (case, lo)
    result: Optional[dict[str, Any]] = None           # {'result': ..., 'seconds': ...}
    seconds: float = 0.0

    @property
    def name(self) -> str:
        return f'{self.env}/generalisation'

    def weights(self) -> np.ndarray:
        return np.vstack([self.users, self.est])

    def block_starts(self) -> list[int]:
        return list(range(0, self.weights().shape[0], GEN_BLOCK))


@dataclass
class Work:
    """Everything one reproduction computes, and what the cache already held."""

    rc: ReproConfig
    cache: FsPath
    experiments: list[Experiment]
    generalisations: list[Generalisation]

    def experiment(self, env: str, label: str) -> Experiment:
        return next(e for e in self.experiments if e.env == env and e.label == label)


def _labels(ablations: bool) -> list[tuple[str, dict[str, Any]]]:
    labels = [(m, {'method': m}) for m in METHODS]
    return labels + (list(ABLATIONS.items()) if ablations else [])


def gen_parts(env: str, scen: Scenario, rc: ReproConfig) -> tuple:
    """Return the cache key of one environment's generalisation result."""
    return (CACHE_VERSION, [env, source_key(scen), asdict(rc), GEN_PLANNER])


def plan_work(rc: ReproConfig, scenarios: dict[str, Scenario], cache: FsPath,
              ablations: bool = False) -> Work:
    """List every experiment and generalisation of ``scenarios``; read what is cached."""
    exps: list[Experiment] = []
    gens: list[Generalisation] = []
    for env, scen in scenarios.items():
        for label, fields in _labels(ablations):
            cfg = SimulationConfig(runs=rc.runs, iterations=rc.iterations, seed=rc.seed,
                                   **fields)
            chunks = [list(range(lo, min(lo + rc.chunk, cfg.runs)))
                      for lo in range(0, cfg.runs, rc.chunk)]
            exp = Experiment(env, label, scen, cfg, chunks)
            for ids in chunks:
                got = read_json(cache, exp.cache_name(), exp.parts(ids),
                                check=lambda c, ids=ids: [r['run'] for r in c] == ids)
                if got is not None:
                    exp.records.update({r['run']: r for r in got})
            exps.append(exp)
        if env in DRIVER_ENVS:
            parts = gen_parts(env, scen, rc)
            g = Generalisation(env, scen, parts, *driver_generalisation_plan(scen, rc))
            g.result = read_json(cache, f'{env}-generalisation', parts,
                                 check=lambda v: isinstance(v, dict) and 'result' in v)
            gens.append(g)
    return Work(rc, cache, exps, gens)


# -- the tasks, as workers run them ------------------------------------------------------------

def _task(task: tuple) -> tuple[Any, float]:
    """
    Run one task in a worker; return its result and the CPU seconds it took.

    When a worker moves to another scenario or generalisation case than its last task's, it
    first hands back its resident pages of the mapped pools (``release_mapped``): they stay
    shared in the page cache, and the worker's RSS holds the pools of the task at hand rather
    than every pool it has read (a reproduction worker reached 1.8 GB).
    """
    t = time.process_time()
    kind, where = task[0], task[1]
    if _LAST_TASK[0] != (kind, where):
        release_mapped()
        _LAST_TASK[0] = (kind, where)
    if kind == 'run':
        _, source, cfg, run = task
        out = run_once(worker_scenario(source), cfg, run)
    else:
        _, case, weights = task
        out = solve_block(case, weights)
    return out, time.process_time() - t


_LAST_TASK: list = [None]      # (kind, scenario or case) of this worker's last task


def _tasks(work: Work) -> list[tuple[float, tuple, tuple]]:
    """Return ``(cost, where, task)`` for every task still to do, longest first."""
    todo = []
    for k, exp in enumerate(work.experiments):
        cost = exp.run_cost()
        for ids in exp.chunks:
            for r in ids:
                if r not in exp.records:
                    todo.append((cost, ('run', k, r), ('run', exp.scen.source, exp.cfg, r)))
    for k, g in enumerate(work.generalisations):
        if g.result is not None:
            continue
        w = g.weights()
        cost = SOLVE_SECONDS.get(g.env, 0.1) * GEN_BLOCK
        for c, case in enumerate(g.cases):
            for lo in g.block_starts():
                todo.append((cost, ('solve', k, (c, lo)),
                             ('solve', case, w[lo:lo + GEN_BLOCK])))
    todo.sort(key=lambda t: -t[0])                  # stable: chunks stay in run order
    return todo


def _finish_generalisation(work: Work, g: Generalisation) -> None:
    """Assemble one generalisation from its solved blocks and cache it."""
    from pref_learning_ros.environments import load_scenario
    from pref_learning_ros.experiments.reproduce.generalisation import (
        driver_generalisation_result)
    feats = []
    for c, case in enumerate(g.cases):
        controls = np.concatenate([g.blocks[(c, lo)] for lo in g.block_starts()])
        feats.append(load_scenario(case).env.features(controls))
    g.result = {'result': driver_generalisation_result(g.users, g.est, g.owner, feats),
                'seconds': g.seconds}
    write_json(work.cache, f'{g.env}-generalisation', g.parts, g.result)
    g.blocks.clear()


def _store(work: Work, where: tuple, out: Any, cpu: float) -> Optional[str]:
    """File one finished task; write its chunk or generalisation when complete."""
    kind, k, what = where
    if kind == 'run':
        exp = work.experiments[k]
        exp.records[what] = {**out, 'seconds': cpu}
        ids = next(ids for ids in exp.chunks if what in ids)
        if all(r in exp.records for r in ids):
            write_json(work.cache, exp.cache_name(), exp.parts(ids),
                       [exp.records[r] for r in ids])
        return exp.name
    g = work.generalisations[k]
    g.blocks[what] = out
    g.seconds += cpu
    if len(g.blocks) == len(g.cases) * len(g.block_starts()):
        _finish_generalisation(work, g)
    return g.name


def _bars(work: Work, bar: Bar) -> dict[str, tuple[Optional[Callable], Callable]]:
    """Open one bar per experiment (runs) and generalisation (solve blocks), cached ones full."""
    bars = {}
    for exp in work.experiments:
        bars[exp.name] = bar(exp.cfg.runs, exp.name)
        if bars[exp.name][0] and exp.records:
            bars[exp.name][0](len(exp.records))
    for g in work.generalisations:
        total = len(g.cases) * len(g.block_starts())
        bars[g.name] = bar(total, g.name)
        if bars[g.name][0] and g.result is not None:
            bars[g.name][0](total)
    return bars


def run_work(work: Work, executor: Executor, bar: Bar) -> dict[str, float]:
    """
    Compute every task still to do on ``executor``, longest first; return wall seconds.

    The figure returned per experiment is the wall time from the start of the stream to its
    last task's end (0 for one read back whole from the cache): what a user waits for it.
    """
    todo = _tasks(work)
    for source in {t[2][1] for t in todo if t[2][0] == 'run'}:
        executor.warm(worker_scenario, source)         # a cluster's workers load pools once
    bars = _bars(work, bar)
    wall: dict[str, float] = dict.fromkeys(bars, 0.0)
    t0 = time.perf_counter()
    try:
        for i, (out, cpu) in executor.imap(_task, [t[2] for t in todo]):
            name = _store(work, todo[i][1], out, cpu)
            wall[name] = time.perf_counter() - t0
            if bars[name][0]:
                bars[name][0](1)
    finally:
        for _, close in bars.values():
            close()
    return wall


def plan_table(work: Work, jobs: int) -> list[str]:
    """Describe the work for ``--dry-run``: chunks, cached share, estimated time per part."""
    lines = [f'{"experiment":<32} {"chunks":>9} {"runs to do":>10} {"est. CPU":>10} '
             f'{"est. wall":>10}']
    total = 0.0
    for exp in work.experiments:
        done = sum(all(r in exp.records for r in ids) for ids in exp.chunks)
        todo = sum(r not in exp.records for ids in exp.chunks for r in ids)
        cpu = todo * exp.run_cost()
        total += cpu
        lines.append(f'{exp.name:<32} {done:>4}/{len(exp.chunks):<4} {todo:>10} '
                     f'{_mins(cpu):>10} {_mins(cpu / jobs):>10}')
    for g in work.generalisations:
        n = 0 if g.result is not None else len(g.cases) * len(g.block_starts())
        cpu = n * GEN_BLOCK * SOLVE_SECONDS.get(g.env, 0.1)
        total += cpu
        lines.append(f'{g.name:<32} {"cached" if g.result else "to do":>9} {n:>10} '
                     f'{_mins(cpu):>10} {_mins(cpu / jobs):>10}')
    lines.append(f'{"total":<32} {"":>9} {"":>10} {_mins(total):>10} '
                 f'{_mins(total / jobs):>10}  (on {jobs} worker{"s" * (jobs > 1)})')
    return lines


def _mins(seconds: float) -> str:
    return f'{seconds / 60:.1f} min'
