"""
The work of each ``pref-learning`` subcommand, one ``cmd_*`` function per subcommand.

Each takes the parsed arguments (``cli.build_parser``) and returns an exit code; an input it
cannot use raises ``InputError`` or ``ScenarioError``, which ``cli.main`` turns into exit code
3 with a one-line message.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Optional

import numpy as np
from pref_learning_ros.core.model import check_weights, Sense
from pref_learning_ros.environments import bundled_scenarios, load_scenario
from pref_learning_ros.errors import InputError

__all__ = ['cmd_bank_build', 'cmd_check', 'cmd_compare', 'cmd_plan', 'cmd_reproduce',
           'cmd_scenarios', 'cmd_simulate', 'InputError']


def _progress(total: int, desc: str, enabled: bool, unit: str = 'run'):
    """Make a tqdm bar on stderr, or a no-op when tqdm is missing or output is not wanted."""
    if not enabled:
        return None, lambda: None
    try:
        from tqdm import tqdm
    except ImportError:
        return None, lambda: None
    bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True)
    return bar.update, bar.close


def _jobs(n: int) -> int:
    """Resolve a ``--jobs`` value: 0 means every core."""
    return n if n > 0 else (os.cpu_count() or 1)


def _parse_weights(text: str, dim: int) -> np.ndarray:
    """Read ``'1,2,3'`` (or ``'1 2 3'``) as a checked weight vector of ``dim`` entries."""
    parts = [p for p in text.replace(',', ' ').split() if p]
    try:
        w = np.array([float(p) for p in parts])
    except ValueError:
        raise InputError(f'weights must be numbers separated by commas, got {text!r}') from None
    try:
        return check_weights(w, dim)
    except ValueError as exc:
        raise InputError(str(exc)) from None


def _check_out(path: Optional[str]) -> None:
    """Fail before a long run, not after it, when ``--out``'s folder does not exist."""
    if path:
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise InputError(f'cannot write {path}: folder {folder} does not exist')


def _executor(jobs: int, scheduler: Optional[str]):
    """Return the runs' executor: local processes, or Dask for ``--scheduler`` (see docs)."""
    from pref_learning_ros.experiments.parallel import make_executor
    try:
        return make_executor(jobs, scheduler)
    except (ValueError, OSError) as exc:       # an empty or unreachable scheduler address
        raise InputError(str(exc)) from None


def cmd_simulate(args: argparse.Namespace) -> int:
    from pref_learning_ros.experiments.simulation import SimulationConfig, simulate
    scen = load_scenario(args.scenario)
    if args.start_goal is not None:
        scen.planner(args.start_goal)          # validates the index
    _check_out(args.out)
    cfg = SimulationConfig(method=args.method, runs=args.runs, iterations=args.iterations,
                           seed=args.seed, bank_size=args.bank_size, p=args.p, form=args.form,
                           user_model=args.user_model, temperature=args.temperature,
                           pair=args.start_goal)
    jobs = _jobs(args.jobs)
    executor = _executor(jobs, args.scheduler) if args.scheduler is not None else None
    update, close = _progress(cfg.runs, f'{scen.name}/{cfg.method}', not args.quiet)
    try:
        result = simulate(scen, cfg, jobs=jobs, progress=update, executor=executor)
    finally:
        close()
        if executor is not None:
            executor.close()
    s = result['summary']
    print(f'{scen.name}  method={cfg.method}  runs={cfg.runs}  seed={cfg.seed}')
    print(' k   path err mean  median    q25    q75   weight err mean  easiness mean')
    for k in range(cfg.iterations):
        pe, we, ea = s['path_error'], s['weight_error'], s['easiness']
        print(f'{k + 1:2d}   {pe["mean"][k]:13.4f} {pe["median"][k]:7.4f} {pe["q25"][k]:6.4f} '
              f'{pe["q75"][k]:6.4f}   {we["mean"][k]:15.4f}  {ea["mean"][k]:13.4f}')
    print(f'mean easiness {s["easiness_mean"]:.4f}; users with optimum <= 0: '
          f'{100 * s["share_optimum_nonpositive"]:.1f}%; fallback queries: '
          f'{s["fallback_queries"]}')
    if args.out:
        with open(args.out, 'w') as fh:
            json.dump(result, fh, indent=1, sort_keys=True)
            fh.write('\n')
        print(f'wrote {args.out}')
    return 0


def cmd_plan(args: argparse.Namespace) -> int:
    scen = load_scenario(args.scenario)
    w = _parse_weights(args.weights, scen.dim)
    if not scen.weight_space.contains(w)[0] and scen.weight_space.kind == 'cone':
        print('warning: the weights lie outside the admissible cone of this scenario',
              file=sys.stderr)
    path = scen.planner(args.start_goal).optimal_path(w)
    score = 'cost' if scen.sense is Sense.COST else 'reward'
    out = {'scenario': scen.name, 'start_goal': args.start_goal, 'weights': w.tolist(),
           score: float(path.features @ w),
           'features': dict(zip(scen.feature_names, path.features.tolist())),
           'poses': path.poses.round(6).tolist()}
    controls = getattr(path, 'controls', None)
    if controls is not None:
        out['controls'] = np.asarray(controls).round(6).tolist()
    print(json.dumps(out, indent=1))
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from pathlib import Path

    from pref_learning_ros.experiments.reproduce import plan, reproduce
    jobs = _jobs(args.jobs)
    if args.dry_run:
        for line in plan(Path(args.out), quick=args.quick, envs=args.env,
                         ablations=args.ablations, jobs=jobs):
            print(line)
        return 0

    def bar(total: int, desc: str):      # runs, or blocks of generalisation solves
        return _progress(total, desc, not args.quiet,
                         'block' if desc.endswith('generalisation') else 'run')

    from pref_learning_ros.experiments.parallel import use_executor
    wall: dict = {}
    t = time.perf_counter()
    with use_executor(_executor(jobs, args.scheduler)):      # one pool for the whole run
        res = reproduce(Path(args.out), quick=args.quick, jobs=jobs, envs=args.env, bar=bar,
                        ablations=args.ablations, wall=wall, study=Path(args.study))
    for env, r in res['environments'].items():
        s = r['summary']
        print(f"{env}: final mean path error regret {s['regret']['path_error']['mean'][-1]:.4f}"
              f", entropy {s['entropy']['path_error']['mean'][-1]:.4f}; median 0 from "
              f"iteration {r['regret_median_zero_by']} (regret), "
              f"{r['entropy_median_zero_by']} (entropy)")
    done = {k: round(v, 1) for k, v in wall.items() if v > 0}
    print(f'wall time {time.perf_counter() - t:.0f} s; each part done after (s): '
          + (json.dumps(done) if done else 'all read back from the cache'))
    out = Path(args.out)
    print(f'wrote {out / "report.md"}' + (f' and {out / "ablations.md"}' if args.ablations
                                          else ''))
    return 0


def cmd_scenarios(args: argparse.Namespace) -> int:
    for name in bundled_scenarios():
        print(name)
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    """Validate a scenario and print what its environment says of it (sizes, distinct paths)."""
    print(load_scenario(args.scenario).describe())
    return 0


def cmd_bank_build(args: argparse.Namespace) -> int:
    """Build the pool and global bank of each scenario (a no-op when cached)."""
    import time
    jobs = _jobs(args.jobs)
    scenarios = [load_scenario(s) for s in args.scenarios]     # all checked before any work
    for scen in scenarios:
        t0 = time.perf_counter()
        summary = scen.build_caches(jobs=jobs, progress=not args.quiet, rebuild=args.rebuild)
        if summary is None:
            print(f'{scen.name}: {scen.environment} scenarios plan exactly; '
                  'there is no bank to build')
        else:
            print(f'{scen.name}: {summary}; {time.perf_counter() - t0:.1f} s')
    return 0


def _read_result(path: str, metric: str) -> dict:
    """Read a ``simulate --out`` file, checking the parts ``compare`` uses."""
    try:
        with open(path) as fh:
            doc = json.load(fh)
    except (OSError, ValueError) as exc:
        raise InputError(f'cannot read result file {path}: {exc}') from None
    try:
        runs = doc['runs']
        doc['config']['method']
        rows = [list(map(float, r[metric])) for r in runs]
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f'{path} is not a simulate result file with {metric!r} per run '
                         f'({type(exc).__name__}: {exc})') from None
    if not rows or len({len(r) for r in rows}) != 1 or not rows[0]:
        raise InputError(f'{path}: every run must have the same, non-zero number of '
                         f'{metric!r} values')
    return doc


def cmd_compare(args: argparse.Namespace) -> int:
    """Per-iteration path error of two result files, with a one-sided Mann-Whitney U test."""
    from scipy.stats import mannwhitneyu
    res = [_read_result(f, args.metric) for f in (args.first, args.second)]
    a, b = (np.array([r[args.metric] for r in x['runs']], dtype=float) for x in res)
    if a.shape[1] != b.shape[1]:
        raise InputError('the two result files have different iteration counts')
    na, nb = (x['config']['method'] for x in res)
    print(f'{args.metric}: {na} ({a.shape[0]} runs) vs {nb} ({b.shape[0]} runs); '
          f'p = one-sided Mann-Whitney U that {na} is lower')
    print(' k   mean A  mean B   median A median B   p')
    for k in range(a.shape[1]):
        p = mannwhitneyu(a[:, k], b[:, k], alternative='less').pvalue
        print(f'{k + 1:2d}  {a[:, k].mean():7.4f} {b[:, k].mean():7.4f}   '
              f'{np.median(a[:, k]):8.4f} {np.median(b[:, k]):8.4f}   {p:.3g}')
    p_all = mannwhitneyu(a.mean(axis=1), b.mean(axis=1), alternative='less').pvalue
    print(f'per-run mean over all iterations: {a.mean():.4f} vs {b.mean():.4f}, p = {p_all:.3g}')
    return 0
