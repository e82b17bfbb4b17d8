"""
Core benchmarks (issue 2): regret selection, its posterior update, and lattice planning.

Run with ``./run bench`` or ``python benchmarks/bench_core.py``. Prints medians over repeats;
the machine is shared, so compare figures from one run rather than across runs. The large
regret selection is printed beside the previous release's full scan (ac645d6, frozen in
``test/naive_kernels.py``) on the same bank and posteriors, repeats interleaved, as a ratio; the
MH posterior update beside the step-by-step sampler (740ab76, ``test/previous_mh.py``) and beside
the numpy block walk of the previous release (6772d7a), which ``core.mh`` still runs without numba.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import time
import tracemalloc

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, 'test'))

import naive_kernels as previous  # noqa: E402
import numpy as np  # noqa: E402
from pref_learning_ros.core import mh  # noqa: E402
from pref_learning_ros.core.learning import Learner, select_max_regret  # noqa: E402
from pref_learning_ros.core.mh import mh_samples  # noqa: E402
from pref_learning_ros.environments import load_scenario  # noqa: E402
from pref_learning_ros.experiments.simulation import build_bank  # noqa: E402
import previous_mh  # noqa: E402


def timed(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def bench_small(scen, repeats: int) -> float:
    """One answer (posterior update) plus the next selection, |Ω| = 200, Mobile-S."""
    rng = np.random.default_rng(0)
    bank = build_bank(scen, 0, scen.weight_space.sample(rng, 200))
    times = []
    for run in range(repeats):
        learner = Learner(bank)
        q = learner.select()
        for k in range(10):
            t = time.perf_counter()
            learner.answer(q.id, (run + k) % 2)
            q = learner.select()
            times.append(time.perf_counter() - t)
    return statistics.median(times)


def bench_large(scen, n: int, repeats: int) -> None:
    """One selection over n² pairs, first question and after 5 answers, beside the old scan."""
    rng = np.random.default_rng(1)
    bank = build_bank(scen, 0, scen.weight_space.sample(rng, n))
    learner = Learner(bank)
    posteriors = {'no answer': learner.log_posterior}
    for k in range(5):                      # a non-trivial posterior
        learner.answer(learner.select().id, k % 2)
    posteriors['5 answers'] = learner.log_posterior
    print(f'regret selection, |Omega| = {n} ({n ** 2:.0e} pairs, {bank.n_paths} distinct '
          f'paths):')
    for label, log_post in posteriors.items():
        new = select_max_regret(bank, log_post)
        old = previous.select_max_regret(bank, log_post)
        same = ('same pair and value' if (new.i, new.j, new.value, new.fallback) == old
                else f'DIFFERENT: {new} vs {old}')
        tracemalloc.start()
        select_max_regret(bank, log_post)
        peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
        tracemalloc.stop()
        t_new, t_old = [], []
        for _ in range(repeats):
            t_new += timed(lambda: select_max_regret(bank, log_post), 1)
            t_old += timed(lambda: previous.select_max_regret(bank, log_post), 1)
        a, b = statistics.median(t_new), statistics.median(t_old)
        print(f'    {label:9s}: median {a:7.3f} s (target <= 0.2 s), previous {b:7.3f} s -> '
              f'{b / a:5.1f}x; peak traced memory {peak:6.1f} MiB; {same}')


def _numpy_walk(answers: np.ndarray, d: int, seed: int) -> np.ndarray:
    """Run the previous release's MH update: the numpy block walk (no compiled kernel)."""
    kernel, mh.walk_kernel = mh.walk_kernel, lambda: None
    try:
        return mh_samples(answers, d, np.random.default_rng(seed))
    finally:
        mh.walk_kernel = kernel


def bench_mh(d: int, repeats: int) -> None:
    """One MH update (10 Driver-scale answers, 6,000 proposals) beside the two previous ones."""
    answers = np.random.default_rng(d).normal(scale=3.0, size=(10, d))
    mh_samples(answers, d, np.random.default_rng(0))        # load (or compile) the kernel
    new, block, loop = [], [], []
    for r in range(repeats):                # interleaved, the same generator seed for all three
        new += timed(lambda: mh_samples(answers, d, np.random.default_rng(r)), 1)
        block += timed(lambda: _numpy_walk(answers, d, r), 1)
        loop += timed(lambda: previous_mh.mh_samples(answers, d, np.random.default_rng(r)), 1)
    same = all(np.array_equal(mh_samples(answers, d, np.random.default_rng(r)),
                              previous_mh.mh_samples(answers, d, np.random.default_rng(r)))
               and np.array_equal(_numpy_walk(answers, d, r),
                                  previous_mh.mh_samples(answers, d, np.random.default_rng(r)))
               for r in range(3))
    a, b, c = statistics.median(new), statistics.median(block), statistics.median(loop)
    engine = 'compiled walk' if mh.walk_kernel() is not None else 'numpy walk (no numba)'
    print(f'MH posterior update, d = {d:2d}:                       median {a * 1e3:8.3f} ms'
          f'   (target <= 20 ms; {engine}), previous release (numpy block walk) '
          f'{b * 1e3:.3f} ms -> {b / a:4.2f}x, step-by-step {c * 1e3:.3f} ms -> {c / a:4.2f}x; '
          f'{"bitwise equal samples" if same else "DIFFERENT samples"}')


def bench_planning(scen, repeats: int) -> float:
    rng = np.random.default_rng(2)
    w = scen.weight_space.sample(rng, 200)
    planner = scen.planner(0)
    planner.optimal_paths(w[:2])            # warm-up
    return statistics.median(timed(lambda: planner.optimal_paths(w), repeats))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--large', type=int, default=10_000, help='|Ω| of the large selection')
    ap.add_argument('--repeats', type=int, default=5)
    args = ap.parse_args()
    scen = load_scenario('mobile-s')

    small = bench_small(scen, 20)
    print(f'regret selection + posterior update, |Omega| = 200:   median {small * 1e3:8.3f} ms'
          f'   (target <= 1 ms)')
    for d in (4, 10):
        bench_mh(d, args.repeats * 4)
    bench_large(scen, args.large, args.repeats)
    plan = bench_planning(scen, args.repeats * 3)
    print(f'200 optimal Mobile-S paths:                            median {plan:8.3f} s'
          f'   (target <= 0.5 s)')
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f'process peak RSS {rss:.0f} MiB')


if __name__ == '__main__':
    main()
