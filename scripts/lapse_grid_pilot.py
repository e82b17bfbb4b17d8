"""
The pilot that chose the default learner's lapse grid (docs/learners.md, "noise grid").

Runs ``simulation.run_once`` (seed 0) with candidate ``LookaheadSettings`` on simulated users and
prints each one's final median and mean path error and the first question with median 0:

    python scripts/lapse_grid_pilot.py [--env mobile-s] [--runs 200]
        [--user logistic:1 --user pstep:0.85 ...] [--grid none --grid lapse3 ...]
"""

import argparse

import numpy as np
from pref_learning_ros.core.lookahead import LookaheadLearner, LookaheadSettings
from pref_learning_ros.environments.loading import load_scenario
from pref_learning_ros.experiments import simulation as sim
from pref_learning_ros.experiments.learner_study import memoise_banks
from pref_learning_ros.experiments.learner_tables import median_zero_from

WIDE = {'top_paths': 100, 'kernel': 'pruned'}
GRIDS = {
    'none': LookaheadSettings(**WIDE),
    'lapse3': LookaheadSettings(**WIDE, lapses=(0.0, 0.05, 0.15)),
    'lapse4': LookaheadSettings(**WIDE, lapses=(0.0, 0.05, 0.15, 0.3)),
    'lapse5': LookaheadSettings(**WIDE, lapses=(0.0, 0.05, 0.15, 0.3, 0.6)),
    'lapse6-prior': LookaheadSettings(**WIDE, lapses=(0.0, 0.02, 0.05, 0.15, 0.3, 0.6),
                                      lapse_prior=(0.3, 0.3, 0.15, 0.1, 0.1, 0.05)),
}


def config(user: str, runs: int, grid: str) -> sim.SimulationConfig:
    """Return the run configuration of a ``model:value`` user (``logistic:1``, ``pstep:0.7``)."""
    model, _, value = user.partition(':')
    kw = {'temperature': float(value)} if model == 'logistic' else (
        {'p': float(value)} if model == 'pstep' else {})
    return sim.SimulationConfig(method=grid, runs=runs, user_model=model, **kw)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--env', default='mobile-s')
    ap.add_argument('--runs', type=int, default=200)
    ap.add_argument('--user', action='append')
    ap.add_argument('--grid', action='append', choices=sorted(GRIDS))
    a = ap.parse_args()
    scen = memoise_banks(load_scenario(a.env))
    scen.prepare(jobs=1)
    plain = sim.make_learner

    def make_learner(scenario, cfg, pair, bank, p, seed):
        if cfg.method in GRIDS:
            return LookaheadLearner(bank, GRIDS[cfg.method])
        return plain(scenario, cfg, pair, bank, p, seed)

    sim.make_learner = make_learner
    for user in a.user or ['logistic:1', 'pstep:0.85', 'pstep:0.7']:
        for grid in a.grid or list(GRIDS):
            cfg = config(user, a.runs, grid)
            pe = np.array([sim.run_once(scen, cfg, r)['path_error'] for r in range(a.runs)])
            med = np.median(pe, axis=0)
            print(f'{a.env} {user} {grid}: final median {med[-1]:.4g}, mean '
                  f'{pe[:, -1].mean():.4g}, median 0 from {median_zero_from(med)}', flush=True)


if __name__ == '__main__':
    main()
