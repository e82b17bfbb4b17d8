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
    ('mobile-s', 'regret'): 0.07, ('mobile-s', 'entropy'): 0.5,
    ('mobile-s', 'sample-regret'): 0.51, ('mobile-s', 'regret-literal'): 0.07,
    ('mobile-s', 'random'): 0.07,
    ('driver', 'regret'): 0.77, ('driver', 'entropy'): 2.0, ('driver', 'sample-regret'): 1.07,
    ('driver', 'regret-literal'): 0.76, ('driver', 'random'): 0.76,
    ('extended-driver', 'regret'): 1.25, ('extended-driver', 'entropy'): 3.05,
    ('extended-driver', 'sample-regret'): 1.65, ('extended-driver', 'regret-literal'): 1.33,
    ('extended-driver', 'random'): 1.37,
}
SOLVE_SECONDS = {'driver': 0.03, 'extended-driver': 0.055}
