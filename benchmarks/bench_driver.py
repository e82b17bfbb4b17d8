#!/usr/bin/env python3
"""
Driver benchmarks (issue 4 targets): batch simulation, one optimal path, a 1,000-weight bank.

    python benchmarks/bench_driver.py                 # all four
    python benchmarks/bench_driver.py --skip-bank     # the quick three
    python benchmarks/bench_driver.py --only-planner  # the fourth alone

1. simulate and featurise 1,000,000 uniform random control vectors (target <= 10 s);
2. one optimal path, all starts included, with the scenario's cached 1M look-up pool
   (target <= 0.3 s median);
3. a 1,000-weight bank from scratch on ``--jobs`` processes into a temporary cache folder
   (target <= 5 min on 2 cores); the look-up pool is loaded from the normal cache;
4. the planner beside the previous release's objective and search (8c3b07f, frozen in
   ``test/previous_planner.py``) on the generalisation experiment's weights, CPU time per solve,
   old and new interleaved, with ``GEN_PLANNER`` and with the scenario's default settings; the
   new planner given blocks of ``GEN_BLOCK`` weights (as ``solve_block`` and the bank builder
   do) and one weight at a time (as the simulation runs ask); every answer is compared too.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, 'test'))

from pref_learning_ros.environments import load_scenario  # noqa: E402
from pref_learning_ros.environments.driver import bank as driver_bank  # noqa: E402
from pref_learning_ros.environments.driver.planner import DriverPlanner  # noqa: E402
from pref_learning_ros.environments.driver.simulator import random_controls  # noqa: E402
from pref_learning_ros.experiments.reproduce.config import GEN_PLANNER, ReproConfig  # noqa: E402
from pref_learning_ros.experiments.reproduce.generalisation import (  # noqa: E402
    driver_generalisation_plan, GEN_BLOCK)
import previous_planner  # noqa: E402


def bench_batch(scenario: str, n: int, repeats: int) -> list[float]:
    env = load_scenario(scenario).env
    times = []
    for r in range(repeats):
        t0 = time.perf_counter()
        feats = env.features(random_controls(np.random.default_rng(r), n))
        times.append(time.perf_counter() - t0)
        assert feats.shape == (n, env.dim)
    return times


def bench_optimal_path(scenario: str, n_weights: int) -> tuple[list[float], float]:
    scen = load_scenario(scenario)
    t0 = time.perf_counter()
    planner = scen.planner()                       # loads (or first builds) the 1M pool
    t_pool = time.perf_counter() - t0
    w = scen.weight_space.sample(np.random.default_rng(123), n_weights)
    times = []
    for row in w:
        t0 = time.perf_counter()
        planner.optimal_path(row)
        times.append(time.perf_counter() - t0)
    return times, t_pool


def bench_bank(scenario: str, n_weights: int, jobs: int) -> float:
    scen = load_scenario(scenario)
    planner = scen.planner()
    pool_key = driver_bank.pool_key_of(scen.env, scen.pool_size, scen.pool_seed)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        gb = driver_bank.load_bank(planner, scen.weight_space, n_weights, scen.bank_seed,
                                   pool_key, directory=driver_bank.FsPath(tmp),
                                   name=scen.name, jobs=jobs, progress=True)
        elapsed = time.perf_counter() - t0
    assert gb['weights'].shape[0] == n_weights
    return elapsed


def _cpu(fn) -> tuple[float, object]:
    t = time.process_time()
    out = fn()
    return time.process_time() - t, out


def bench_planner(scenario: str, n_weights: int, gen: bool) -> dict[str, list[float]]:
    """CPU seconds per solve, previous vs current planner, interleaved on the same weights."""
    scen = load_scenario(scenario)
    users, est, _, _ = driver_generalisation_plan(scen, ReproConfig())
    w = np.concatenate([users, est])[:n_weights]
    planner = DriverPlanner(scen.env, scen.pool(), **GEN_PLANNER) if gen else scen.planner()
    times: dict[str, list[float]] = {'old': [], 'new': [], 'new one at a time': []}
    mismatches = 0
    for b, lo in enumerate(range(0, w.shape[0], GEN_BLOCK)):
        ws = w[lo:lo + GEN_BLOCK]
        runs = {'old': lambda: [previous_planner.optimal_controls(planner, row) for row in ws],
                'new': lambda: list(zip(*planner.optimal_controls_many(ws))),
                'new one at a time': lambda: [planner.optimal_controls(row) for row in ws]}
        names = list(runs) if b % 2 == 0 else list(runs)[::-1]
        got = {}
        for name in names:
            t, got[name] = _cpu(runs[name])
            times[name].append(t / ws.shape[0])
        mismatches += sum(not (a[0].tobytes() == c[0].tobytes() and a[1] == c[1])
                          for res in got.values() for a, c in zip(got['old'], res))
    times['mismatches'] = [mismatches]
    return times


def report_planner(scenario: str, n_weights: int) -> None:
    """Print the medians and ratios of ``bench_planner`` for both planner settings."""
    for gen in (True, False):
        n = n_weights if gen else max(n_weights // 3, 1)
        t = bench_planner(scenario, n, gen)
        old = np.median(t['old'])
        line = (f'{scenario}: planner {"GEN_PLANNER" if gen else "default"}, {n} weights, '
                f'median CPU per solve over blocks of {GEN_BLOCK}: previous {old * 1e3:.1f} ms')
        for name, how in (('new', 'together'), ('new one at a time', 'one at a time')):
            line += (f', now {how} {np.median(t[name]) * 1e3:.1f} ms '
                     f'({old / np.median(t[name]):.2f}x)')
        print(line + f'; answers differing: {t["mismatches"][0]}')


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--samples', type=int, default=1_000_000)
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--paths', type=int, default=30, help='weights for the optimal-path timing')
    ap.add_argument('--bank', type=int, default=1000)
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--skip-bank', action='store_true')
    ap.add_argument('--planner-weights', type=int, default=60,
                    help='generalisation weights for the planner comparison (default settings: '
                    'a third of them)')
    ap.add_argument('--only-planner', action='store_true')
    ap.add_argument('--scenarios', nargs='+', default=['driver', 'extended-driver'])
    args = ap.parse_args(argv)
    print(f'# bench_driver  cpus={os.cpu_count()}  numpy {np.__version__}')
    if args.only_planner:
        for scen in args.scenarios:
            report_planner(scen, args.planner_weights)
        return 0
    for scen in args.scenarios:
        t = bench_batch(scen, args.samples, args.repeats)
        print(f'{scen}: simulate+featurise {args.samples:,} random controls: median '
              f'{np.median(t):.2f} s over {len(t)} (min {min(t):.2f}, max {max(t):.2f}); '
              f'target <= 10 s')
    for scen in args.scenarios:
        t, t_pool = bench_optimal_path(scen, args.paths)
        print(f'{scen}: one optimal path (64 screened starts + 8 pool starts, 3 L-BFGS-B '
              f'polishes, 1M look-up): median {np.median(t):.3f} s, p90 '
              f'{np.percentile(t, 90):.3f} s, max {max(t):.3f} s over {len(t)} weights; '
              f'target <= 0.3 s median  (pool load {t_pool:.2f} s)')
    for scen in args.scenarios:
        report_planner(scen, args.planner_weights)
    if not args.skip_bank:
        for scen in args.scenarios:
            t = bench_bank(scen, args.bank, args.jobs)
            print(f'{scen}: {args.bank}-weight bank from scratch on {args.jobs} processes: '
                  f'{t:.1f} s ({t / 60:.2f} min); target <= 5 min')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
