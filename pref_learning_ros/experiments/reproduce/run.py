"""
``pref-learning reproduce``: the paper's experiments, figures and a report beside its numbers.

Every run of every (environment, method) experiment and every generalisation solve is one task
in a single longest-first stream over one executor (``schedule``); each experiment's records
are cached as JSON chunks under ``<out>/cache`` (keyed by every setting), so an interrupted
reproduction resumes where it stopped; the generalisation results are cached the same way.
``dry_run`` lists the work and its estimated time instead of doing it. Figures are PNG
(``figures``), numbers go to ``results.json`` and the comparison with the paper to
``report.md`` (``report``). ``--ablations`` adds runs of further methods on the same users
(regret on MH samples, the paper-literal regret form, random queries), written to their own
``ablations.json`` and ``ablations.md`` (with the learner study's tables) and figure, so that
``results.json`` and ``report.md`` are the same with or without them.
"""

from __future__ import annotations

from dataclasses import asdict
import json
from pathlib import Path as FsPath
import time
from typing import Any, Callable, Optional

import numpy as np
from pref_learning_ros.cache import cached_json
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.environments.base import Scenario
from pref_learning_ros.errors import ScenarioError
from pref_learning_ros.experiments.parallel import current_executor, make_executor
from pref_learning_ros.experiments.reproduce.analysis import (ablation_summary, median_zero_by,
                                                              setup_of, significance)
from pref_learning_ros.experiments.reproduce.config import (ABLATIONS, CONVERGED, DRIVER_ENVS,
                                                            ENVIRONMENTS, FULL, METHODS, QUICK,
                                                            ReproConfig)
from pref_learning_ros.experiments.reproduce.figures import (figure2, plot_ablations,
                                                             plot_generalisation, plot_learning)
from pref_learning_ros.experiments.reproduce.generalisation import (generalisation_learned,
                                                                    generalisation_pairs)
from pref_learning_ros.experiments.reproduce.report import write_ablation_report, write_report
from pref_learning_ros.experiments.reproduce.schedule import (gen_parts, plan_table, plan_work,
                                                              run_work, Work)
from pref_learning_ros.experiments.simulation import summarise

__all__ = ['ablation_environment', 'plan', 'reproduce', 'run_environment']

Bar = Callable[[int, str], tuple[Optional[Callable], Callable]]    # (total, label) -> bar
Records = list[dict[str, Any]]


def _cpu(records: Records) -> float:
    """Return the CPU seconds a list of runs took, as each record stored it."""
    return float(sum(r.get('seconds', 0.0) for r in records))


def _generalise(env: str, scen: Scenario, runs: dict[str, Records], rc: ReproConfig,
                work: Work) -> tuple[dict[str, Any], float]:
    """Return the generalisation results of ``env`` and their CPU seconds (both cached)."""
    if env in DRIVER_ENVS:
        gen = next(g for g in work.generalisations if g.env == env).result
        return {'generalisation': gen['result'], 'generalisation_learned': {}}, gen['seconds']

    def compute() -> dict[str, Any]:
        t = time.process_time()
        return {'result': generalisation_pairs(scen, rc), 'seconds': time.process_time() - t}

    gen = cached_json(work.cache, f'{env}-generalisation', gen_parts(env, scen, rc), compute,
                      check=lambda v: isinstance(v, dict) and 'result' in v)[0]
    learned = {m: generalisation_learned(scen, r) for m, r in runs.items()}
    return {'generalisation': gen['result'], 'generalisation_learned': learned}, gen['seconds']


def ablation_environment(env: str, res: dict[str, Any], work: Work, out: FsPath
                         ) -> dict[str, Any]:
    """
    Return one environment's part of ``ablations.json``: curves, CPU seconds and figure.

    Every ablation runs on the same users as the paper's two methods (``res``, that
    environment's part of ``results.json``); its p-values are against the Regret runs.
    """
    regret = work.experiment(env, 'regret').ordered()
    curves = {m: res['summary'][m] for m in METHODS}
    summary, seconds = {}, {}
    for label in ABLATIONS:
        recs = work.experiment(env, label).ordered()
        seconds[label] = _cpu(recs)
        summary[label] = curves[label] = ablation_summary(recs, regret, work.rc.iterations)
    return {'ablations': summary, 'seconds': seconds,
            'figure': plot_ablations(env, curves, out)}


def run_environment(env: str, scen: Scenario, work: Work, out: FsPath, jobs: int
                    ) -> dict[str, Any]:
    """Return one environment's part of ``results.json`` from its computed ``work``."""
    rc = work.rc
    runs = {m: work.experiment(env, m).ordered() for m in METHODS}
    summary = {m: summarise(r, rc.iterations) for m, r in runs.items()}
    pe = {m: np.array([x['path_error'] for x in r]) for m, r in runs.items()}
    we = {m: np.array([x['weight_error'] for x in r]) for m, r in runs.items()}
    res: dict[str, Any] = {
        'summary': summary,
        'p_path_error': significance(pe['regret'], pe['entropy']),
        'p_weight_error': significance(we['regret'], we['entropy']),
        'seconds': {m: _cpu(r) for m, r in runs.items()},
        'figures': plot_learning(env, runs, out),
        'setup': setup_of(scen, runs['regret']),
        'converged_share': {m: (pe[m] < CONVERGED).mean(axis=0).tolist() for m in METHODS},
    }
    gen, res['seconds']['generalisation'] = _generalise(env, scen, runs, rc, work)
    res.update(gen)
    res['figures'].append(plot_generalisation(env, res['generalisation'], out))
    if env == 'driver':
        res['figure2'] = figure2(scen, rc, out, jobs)
        res['figures'].insert(0, res['figure2']['figure'])
    res['regret_median_zero_by'] = median_zero_by(summary['regret']['path_error']['median'])
    res['entropy_median_zero_by'] = median_zero_by(summary['entropy']['path_error']['median'])
    return res


def _checked(envs: Optional[list[str]]) -> list[str]:
    envs = list(ENVIRONMENTS) if envs is None else envs
    for env in envs:                       # checked before anything is written
        if env not in ENVIRONMENTS:
            raise ScenarioError(f'cannot reproduce {env!r}: the paper has mobile-s, driver and '
                                'extended-driver')
    return envs


def plan(out: FsPath, quick: bool = False, envs: Optional[list[str]] = None,
         ablations: bool = False, jobs: int = 1) -> list[str]:
    """
    Return the ``--dry-run`` table: every experiment, its cached chunks and estimated time.

    Nothing is computed or written; the estimates are the CPU seconds measured for cached
    chunks, else ``config.RUN_SECONDS``, divided by ``jobs`` for the wall time.
    """
    rc = QUICK if quick else FULL
    scenarios = {env: load_scenario(env) for env in _checked(envs)}
    return plan_table(plan_work(rc, scenarios, out / 'cache', ablations), max(1, jobs))


def reproduce(out: FsPath, quick: bool = False, jobs: int = 1,
              envs: Optional[list[str]] = None, bar: Optional[Bar] = None,
              ablations: bool = False, wall: Optional[dict[str, float]] = None,
              scheduler: Optional[str] = None, study: Optional[FsPath] = None
              ) -> dict[str, Any]:
    """
    Run every experiment we can on this machine and write figures, JSON and the report.

    The work runs on the executor of an enclosing ``parallel.use_executor`` block, else on
    Dask at ``scheduler`` (``'local'`` for a ``LocalCluster`` of ``jobs`` workers), else on
    ``jobs`` local processes. ``wall``, if given, receives each experiment's wall seconds
    from the start of the work stream to its last task (0 if read back from the cache).
    ``ablations``: also run the ablations and write ``ablations.json`` and ``ablations.md``
    (the returned dict then has them under ``'ablations'``); ``study``: the learner study's
    ``results.json``, whose tables ``ablations.md`` adds.

    Examples
    --------
    >>> from pathlib import Path
    >>> from pref_learning_ros.experiments.reproduce import reproduce
    >>> res = reproduce(Path('/tmp/rep'), quick=True, envs=['mobile-s'])  # doctest: +SKIP
    >>> sorted(res['environments'])                                     # doctest: +SKIP
    ['mobile-s']

    """
    rc = QUICK if quick else FULL
    envs = _checked(envs)
    out.mkdir(parents=True, exist_ok=True)
    bar = bar or (lambda total, desc: (None, lambda: None))
    scenarios = {env: load_scenario(env) for env in envs}
    for scen in scenarios.values():
        scen.prepare(jobs=jobs)            # Driver: load (or build) the cached banks here, once
    work = plan_work(rc, scenarios, out / 'cache', ablations)
    ex = current_executor()
    own = make_executor(jobs, scheduler) if ex is None else None
    try:
        times = run_work(work, ex or own, bar)
    except BaseException:
        if own is not None:
            own.terminate()
        raise
    if own is not None:
        own.close()
    if wall is not None:
        wall.update(times)
    head = {'config': asdict(rc), 'quick': quick}
    results = {**head, 'environments': {}}
    for env, scen in scenarios.items():
        results['environments'][env] = run_environment(env, scen, work, out, jobs)
    (out / 'results.json').write_text(json.dumps(results, indent=1, sort_keys=True))
    write_report(results, rc, out)
    if ablations:
        abl = {**head, 'environments': {
            env: ablation_environment(env, results['environments'][env], work, out)
            for env in scenarios}}
        (out / 'ablations.json').write_text(json.dumps(abl, indent=1, sort_keys=True))
        write_ablation_report(results, abl, rc, out, study)
        results = {**results, 'ablations': abl}
    return results
