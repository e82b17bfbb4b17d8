"""
The learning methods by name: one list that the CLI, the experiments and the nodes share.

- bank methods learn over Ω with the p-model posterior (``learning.Learner``): ``regret`` (the
  paper's maximum regret), ``deterministic`` (the same with p = 1) and ``random`` queries;
- sample methods learn from Metropolis-Hastings samples (``sample_learning.SampleLearner``):
  ``entropy`` (information gain), ``volume`` (volume removal) and ``sample-regret`` (maximum
  regret over the samples, with the bank's paths as the trajectory set);
- lookahead methods learn over Ω × a temperature grid (``lookahead.LookaheadLearner``, issue 12):
  each name is one ``LookaheadSettings`` in ``lookahead.VARIANTS``; ``DEFAULT_METHOD`` is the
  best of them on the learner study (``docs/learners.md``) and what ``simulate`` and the learner
  node run unless told otherwise.
"""

__all__ = ['ALL_METHODS', 'BANK_METHODS', 'DEFAULT_METHOD', 'LOOKAHEAD_METHODS',
           'SAMPLE_METHODS']

BANK_METHODS = ('regret', 'deterministic', 'random')
SAMPLE_METHODS = ('entropy', 'volume', 'sample-regret')
LOOKAHEAD_METHODS = ('lookahead', 'lookahead-told', 'lookahead-nu0', 'lookahead-ratio',
                     'lookahead-pmodel', 'lookahead-pmodel-ratio', 'bayes-regret',
                     'bayes-regret-ratio', 'lookahead-est-ratio', 'lookahead-told-est-ratio',
                     'lookahead-told-all', 'lookahead-wide')
ALL_METHODS = BANK_METHODS + SAMPLE_METHODS + LOOKAHEAD_METHODS
DEFAULT_METHOD = 'lookahead-wide'
