"""
Run the learner study of issues 12 and 23 and write reports/learners/{report.md,results.json}.

Usage: ``python scripts/learner_study.py [--env mobile-s ...] [--jobs 1] [--runs 200]
[--method NAME ...] [--user LABEL ...] [--variants] [--only-cached]
[--shard k/n]``. Each cell is cached in
``reports/learners/cache/``. Without ``--method`` every cell is the default learner, Regret,
sample-regret or Entropy under one of the study's users; ``--variants`` adds the study's
lookahead variants on the logistic T = 1 user.
"""

import argparse
from pathlib import Path

from pref_learning_ros.core.methods import LOOKAHEAD_METHODS
from pref_learning_ros.experiments.learner_study import ENVIRONMENTS, run_study


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--env', action='append', choices=ENVIRONMENTS)
    ap.add_argument('--method', action='append', help='methods (default: the four compared)')
    ap.add_argument('--variants', action='store_true',
                    help=f'add the study variants ({", ".join(LOOKAHEAD_METHODS[1:])})')
    ap.add_argument('--user', action='append', help='users by label (default: all), e.g. '
                    '"logistic T=1", "pstep p=0.85", deterministic, "same δ=5"')
    ap.add_argument('--jobs', type=int, default=1)
    ap.add_argument('--runs', type=int, default=200)
    ap.add_argument('--out', default='reports/learners')
    ap.add_argument('--only-cached', action='store_true', help='tables from cached cells only')
    ap.add_argument('--shard', default='0/1', help='k/n: compute every n-th cell from k')
    a = ap.parse_args()
    k, n = (int(x) for x in a.shard.split('/'))
    if not 0 <= k < n:
        ap.error('--shard must be k/n with 0 <= k < n')
    run_study(a.env or list(ENVIRONMENTS), Path(a.out), a.jobs, a.runs, a.method,
              a.only_cached, shard=(k, n),
              reproduction=Path('reports/reproduction/results.json'), variants=a.variants,
              only_users=a.user)


if __name__ == '__main__':
    main()
