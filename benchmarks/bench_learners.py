"""
Answer → next query time of the learners (issue 12), in process, as the learner node does it.

For each environment and method: ``runs`` runs of 10 answers from the simulated user; each
step times ``answer`` + ``select`` + the stopping figure (what the node computes between an
answer and the next published query). Prints the median wall and CPU time per step and the
ratio against the paper's Regret in the same run. ``python benchmarks/bench_learners.py``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from pref_learning_ros.core.methods import DEFAULT_METHOD  # noqa: E402
from pref_learning_ros.core.users import LogisticUser, SimulatedUser  # noqa: E402
from pref_learning_ros.environments import load_scenario  # noqa: E402
from pref_learning_ros.experiments.simulation import (make_learner, run_streams,  # noqa: E402
                                                      SimulationConfig)


def steps(env: str, method: str, runs: int) -> tuple[list[float], list[float]]:
    """Return the wall and CPU seconds of every answer → next query step."""
    scen = load_scenario(env)
    wall, cpu = [], []
    for run in range(runs):
        st = run_streams(0, run)
        pair = run % len(scen.start_goal_pairs)
        w_u = scen.weight_space.sample(st.user, 1)[0]
        bank = scen.run_bank(pair, st.bank, scen.bank_size)
        learner = make_learner(scen, SimulationConfig(method=method), pair, bank, scen.p,
                               st.selector_seed)
        user = SimulatedUser(w_u, scen.sense, LogisticUser(1.0), st.answers)
        q = learner.select()
        for _ in range(10):
            choice = user.choose(*learner.query_features(q))
            t, c = time.perf_counter(), time.process_time()
            learner.answer(q.id, choice)
            q = learner.select()
            _ = learner.open_regret
            wall.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--runs', type=int, default=5)
    ap.add_argument('--env', action='append', help='default: mobile-s and driver')
    ap.add_argument('--method', default=DEFAULT_METHOD)
    a = ap.parse_args()
    for env in a.env or ['mobile-s', 'driver']:
        figs = {}
        for m in ('regret', a.method):
            wall, cpu = steps(env, m, a.runs)
            figs[m] = (statistics.median(wall) * 1e3, statistics.median(cpu) * 1e3,
                       float(np.percentile(wall, 90)) * 1e3)
            print(f'{env:10s} {m:12s} answer->query median wall {figs[m][0]:7.2f} ms, '
                  f'cpu {figs[m][1]:7.2f} ms, p90 wall {figs[m][2]:7.2f} ms '
                  f'({len(wall)} steps)', flush=True)
        (w0, c0, _), (w1, c1, _) = figs['regret'], figs[a.method]
        print(f'{env:10s} ratio {a.method}/regret: wall {w1 / w0:.2f}, cpu {c1 / c0:.2f}',
              flush=True)


if __name__ == '__main__':
    main()
