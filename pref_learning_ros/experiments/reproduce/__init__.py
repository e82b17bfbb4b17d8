"""
The paper's reproduction: ``reproduce()`` runs its experiments and writes figures and a report.

- ``config``: sizes (full and quick), methods, ablations, environments, the cache version;
- ``paper``: the paper's reported numbers and the table that sets ours beside them;
- ``generalisation``: train on one case, test the same estimate on others;
- ``analysis``: Mann–Whitney tests, Pearson correlations, convergence, set-up figures;
- ``figures``: the PNG figures (matplotlib, imported only when drawing);
- ``report``: ``report.md``;
- ``schedule``: every run and solve as one longest-first task stream, cached chunk by chunk;
- ``run``: the orchestration: plan, compute, assemble ``results.json``, figures and report.
"""

from pref_learning_ros.experiments.reproduce.run import plan, reproduce

__all__ = ['plan', 'reproduce']
