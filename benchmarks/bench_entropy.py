"""
Entropy benchmarks (issues 5, 13): one information-gain selection and one MH posterior update.

Pairs are 500,000 differences of Driver-scale random features (4-D and 10-D) and M = 100
posterior samples, as in the published Driver experiments. Every figure is printed beside the
previous release's code (ac645d6, frozen in ``test/naive_kernels.py``; the MH update beside the
step-by-step sampler of 740ab76, ``test/previous_mh.py``) on the same inputs in
the same run, repeats interleaved, as a ratio. Medians of wall time and of process CPU time
(the machine is shared: CPU time is what one core spends; wall time includes waiting).

``--real-states`` instead times the selection on the posteriors real Entropy runs visit: the
Driver and Extended Driver learners (the bundled scenarios, their 500,000-pair pools) with
simulated users as ``simulation.run_once`` builds them, iterations 0..9. It prints the pruned
selection beside the unpruned one (the whole pool scored, the code before pruning), same
states, interleaved, and the share of the pool scored in float32 at each iteration.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
import tracemalloc
from typing import Callable

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, 'test'))

import naive_kernels as previous  # noqa: E402
import numpy as np  # noqa: E402
from pref_learning_ros.core.blas_threads import single_thread  # noqa: E402
from pref_learning_ros.core.information_gain import top_candidates  # noqa: E402
from pref_learning_ros.core.sample_learning import (  # noqa: E402
    best_information_gain, mh_samples, SampleLearner)
from pref_learning_ros.core.users import make_choice_model, SimulatedUser  # noqa: E402
from pref_learning_ros.environments import load_scenario  # noqa: E402
from pref_learning_ros.experiments.simulation import run_streams  # noqa: E402
import previous_mh  # noqa: E402


def interleaved(fns: dict[str, Callable[[], object]], repeats: int
                ) -> dict[str, tuple[float, float]]:
    """Run each function ``repeats`` times, in turn; return median (wall, CPU) seconds."""
    wall: dict[str, list[float]] = {k: [] for k in fns}
    cpu: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t, c = time.perf_counter(), time.process_time()
            fn()
            wall[name].append(time.perf_counter() - t)
            cpu[name].append(time.process_time() - c)
    return {k: (statistics.median(wall[k]), statistics.median(cpu[k])) for k in fns}


def peak_mib(fn: Callable[[], object]) -> float:
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    return peak


def previous_one_thread(psi: np.ndarray, samples: np.ndarray):
    with single_thread():
        return previous.best_information_gain(psi, samples)


def bench_dimension(d: int, repeats: int) -> None:
    rng = np.random.default_rng(d)
    psi = rng.normal(scale=3.0, size=(500_000, d))
    answers = rng.normal(scale=3.0, size=(10, d))
    samples = mh_samples(answers, d, rng)
    new_k, new_v = best_information_gain(psi, samples)
    old_k, old_v = previous.best_information_gain(psi, samples)
    same = 'same pair' if new_k == old_k else f'DIFFERENT pair ({new_k} vs {old_k})'
    t = interleaved({'new': lambda: best_information_gain(psi, samples),
                     'old': lambda: previous.best_information_gain(psi, samples),
                     'old1': lambda: previous_one_thread(psi, samples)}, repeats)
    mem_new = peak_mib(lambda: best_information_gain(psi, samples))
    mem_old = peak_mib(lambda: previous.best_information_gain(psi, samples))
    print(f'd = {d:2d}: information-gain selection, 500,000 pairs x M = 100 ({same}, values '
          f'differ by {abs(new_v - old_v):.1e} bits):')
    print(f'    median wall {t["new"][0]:.3f} s (target <= 0.3 s), previous {t["old"][0]:.3f} s'
          f' -> {t["old"][0] / t["new"][0]:.1f}x; previous on one BLAS thread '
          f'{t["old1"][0]:.3f} s -> {t["old1"][0] / t["new"][0]:.1f}x')
    print(f'    median CPU  {t["new"][1]:.3f} s, previous {t["old"][1]:.3f} s -> '
          f'{t["old"][1] / t["new"][1]:.1f}x less CPU')
    print(f'    peak traced memory {mem_new:.0f} MiB (target <= 200 MiB), previous '
          f'{mem_old:.0f} MiB')
    seeds = [int(s) for s in rng.integers(0, 2 ** 31, size=repeats)]
    mh = interleaved({'new': lambda: mh_samples(answers, d, np.random.default_rng(seeds[0])),
                      'old': lambda: previous_mh.mh_samples(answers, d,
                                                            np.random.default_rng(seeds[0]))},
                     repeats)
    same_mh = np.array_equal(mh_samples(answers, d, np.random.default_rng(seeds[0])),
                             previous_mh.mh_samples(answers, d, np.random.default_rng(seeds[0])))
    print(f'    one MH update (10 answers, 6,000 proposals): median wall {mh["new"][0] * 1e3:.1f}'
          f' ms, CPU {mh["new"][1] * 1e3:.1f} ms (target <= 20 ms), step-by-step sampler '
          f'(test/previous_mh.py) {mh["old"][1] * 1e3:.1f} ms CPU -> '
          f'{mh["old"][1] / mh["new"][1]:.2f}x; '
          f'{"bitwise equal samples" if same_mh else "DIFFERENT samples"}')


def entropy_states(name: str, users: int, iterations: int = 10
                   ) -> tuple[np.ndarray, list[tuple[int, int, np.ndarray]]]:
    """Return a scenario's Entropy pool ``ψ`` and the (run, iteration, samples) its runs visit."""
    scen = load_scenario(name)
    pool_a, pool_b = scen.pair_pool(0)
    space = scen.weight_space
    states = []
    for run in range(users):
        st = run_streams(0, run)
        learner = SampleLearner(pool_a, pool_b, scen.sense, method='entropy',
                                cone=space.cone if space.kind == 'cone' else None,
                                seed=st.selector_seed)
        user = SimulatedUser(space.sample(st.user, 1)[0], scen.sense,
                             make_choice_model('logistic', 1.0, scen.p), st.answers)
        for it in range(iterations):
            states.append((run, it, learner.samples))
            q = learner.select()
            learner.answer(q.id, user.choose(*learner.query_features(q)))
    return int(scen.sense) * (np.asarray(pool_a) - np.asarray(pool_b)), states


def bench_real_states(name: str, users: int, repeats: int) -> None:
    psi, states = entropy_states(name, users)
    cpu: dict[str, list[float]] = {'new': [], 'old': []}
    wall: dict[str, list[float]] = {'new': [], 'old': []}
    scored: dict[int, list[float]] = {}
    same = True
    for _, it, samples in states:
        t = interleaved({'new': lambda: best_information_gain(psi, samples),
                         'old': lambda: best_information_gain(psi, samples, prune=False)},
                        repeats)
        for k in t:
            wall[k].append(t[k][0])
            cpu[k].append(t[k][1])
        same &= best_information_gain(psi, samples) == best_information_gain(psi, samples,
                                                                             prune=False)
        scored.setdefault(it, []).append(top_candidates(psi, samples)[1] / psi.shape[0])
    med = {k: (statistics.median(wall[k]), statistics.median(cpu[k])) for k in wall}
    print(f'{name}: Entropy selection on the states of {users} runs x iterations 0..'
          f'{max(scored)} ({psi.shape[0]:,} pairs, d = {psi.shape[1]}, M = 100), pruned vs '
          f'unpruned, interleaved x{repeats}; '
          f'{"every state: same pair, same value" if same else "DIFFERENT results"}:')
    print(f'    median CPU  {med["new"][1]:.3f} s, unpruned {med["old"][1]:.3f} s -> '
          f'{med["old"][1] / med["new"][1]:.1f}x less CPU')
    print(f'    median wall {med["new"][0]:.3f} s, unpruned {med["old"][0]:.3f} s -> '
          f'{med["old"][0] / med["new"][0]:.1f}x')
    print('    share of the pool scored in float32 (median over runs), by iteration: '
          + ', '.join(f'{it}: {100 * statistics.median(v):.1f}%' for it, v in scored.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--repeats', type=int, default=5)
    ap.add_argument('--real-states', action='store_true',
                    help='time the selection on the states real Driver and Extended Driver '
                         'Entropy runs visit, pruned vs unpruned')
    ap.add_argument('--users', type=int, default=3, help='runs per scenario (--real-states)')
    args = ap.parse_args()
    load = os.getloadavg()[0] if hasattr(os, 'getloadavg') else float('nan')
    print(f'load average {load:.1f} on {os.cpu_count()} cores (wall times grow with it; the '
          'ratios and CPU times much less)')
    if args.real_states:
        for name in ('driver', 'extended-driver'):
            bench_real_states(name, args.users, args.repeats)
        return
    for d in (4, 10):
        bench_dimension(d, args.repeats)


if __name__ == '__main__':
    main()
