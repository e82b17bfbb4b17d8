"""
The reproduction's settings: sizes (full and quick), methods, ablations and environments.

Everything here feeds the cache keys of the run chunks and the generalisation results, so a
change to any value (or to ``CACHE_VERSION``) recomputes them instead of reading stale files.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ['ABLATIONS', 'CACHE_VERSION', 'CONVERGED', 'DRIVER_ENVS', 'ENVIRONMENTS', 'FULL',
           'GEN_PLANNER', 'METHODS', 'QUICK', 'ReproConfig', 'RUN_SECONDS', 'SOLVE_SECONDS']

CACHE_VERSION = 4   # bump when run records change (4: each record keeps its CPU seconds)
METHODS = ('regret', 'entropy')
# label: the SimulationConfig fields that differ from the default regret run
ABLATIONS = {
    # the pair of maximum regret (eq. 13) over the MH posterior samples, as in the authors'
    # later scale-feedback work (CoRL 2021) and APReL
    'sample-regret': {'method': 'sample-regret'},
    'regret-literal': {'method': 'regret', 'form': 'literal'},   # the paper's printed ratios
    'random': {'method': 'random'},                    # random distinct pairs, p-model belief
}


@dataclass(frozen=True)
class ReproConfig:
    """Sizes of one reproduction: runs, iterations, generalisation users and estimates."""

    runs: int = 200
    iterations: int = 10
    seed: int = 0
    chunk: int = 20
    gen_users: int = 40
    gen_estimates: int = 200          # per user, Mobile-S (cheap exact planner)
    gen_estimates_driver: int = 50    # per user, Driver: 6 scenarios × optimisations each
    fig2_weights: int = 3000


FULL = ReproConfig()
QUICK = ReproConfig(runs=6, iterations=3, chunk=3, gen_users=3, gen_estimates=12,
                    gen_estimates_driver=4, fig2_weights=40)
DRIVER_ENVS = ('driver', 'extended-driver')
ENVIRONMENTS = ('mobile-s',) + DRIVER_ENVS     # the paper's environments, in running order
# a lighter optimiser for the many generalisation solves (same for training and test cases)
GEN_PLANNER = {'starts': 16, 'pool_starts': 8, 'screen_iters': 50, 'polish': 1, 'seed': 0}
CONVERGED = 0.01     # a run counts as converged at k when its path error is below this

# CPU seconds of one 10-question run, and of one generalisation solve, as measured here (2-core
# machine, one BLAS thread per worker). Only the scheduling order (longest first) and the
# ``--dry-run`` estimates use them; once a chunk is cached its own measured times are used.
RUN_SECONDS = {
    ('mobile-s', 'regret'): 0.16, ('mobile-s', 'entropy'): 0.47,
    ('mobile-s', 'sample-regret'): 0.59, ('mobile-s', 'regret-literal'): 0.21,
    ('mobile-s', 'random'): 0.23,
    ('driver', 'regret'): 1.8, ('driver', 'entropy'): 8.7, ('driver', 'sample-regret'): 2.1,
    ('driver', 'regret-literal'): 1.7, ('driver', 'random'): 1.7,
    ('extended-driver', 'regret'): 2.8, ('extended-driver', 'entropy'): 13.6,
    ('extended-driver', 'sample-regret'): 4.1, ('extended-driver', 'regret-literal'): 3.7,
    ('extended-driver', 'random'): 3.7,
}
SOLVE_SECONDS = {'driver': 0.043, 'extended-driver': 0.12}
