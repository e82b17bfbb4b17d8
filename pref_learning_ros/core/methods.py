"""
The learning methods by name: one list that the CLI, the experiments and the nodes share.

The public face (``ALL_METHODS``: what ``simulate --method`` and the learner node's ``method``
parameter offer) is the paper's methods and the project's learner:

- bank methods learn over Ω with the p-model posterior (``learning.Learner``): ``regret`` (the
  paper's maximum regret), ``deterministic`` (the same with p = 1) and ``random`` queries;
- sample methods learn from Metropolis-Hastings samples (``sample_learning.SampleLearner``):
  ``entropy`` (information gain), ``volume`` (volume removal) and ``sample-regret`` (maximum
  regret over the samples, with the bank's paths as the trajectory set);
- ``lookahead``, the project's learner and ``DEFAULT_METHOD`` (``lookahead.LookaheadLearner``,
  issues 12 and 23): a Bayes learner over Ω × temperatures × lapse rates that asks the question
  whose answer leaves the least expected regret (``docs/learners.md``).

The learner study's lookahead variants (``STUDY_METHODS``, one ``LookaheadSettings`` each in
``lookahead.VARIANTS``) are the study's own configuration: ``simulation.run_once`` and the study
take them, the CLI and the node do not offer them.
"""

__all__ = ['ALL_METHODS', 'BANK_METHODS', 'DEFAULT_METHOD', 'LOOKAHEAD_METHODS',
           'SAMPLE_METHODS', 'STUDY_METHODS']

BANK_METHODS = ('regret', 'deterministic', 'random')
SAMPLE_METHODS = ('entropy', 'volume', 'sample-regret')
DEFAULT_METHOD = 'lookahead'
STUDY_METHODS = ('lookahead-top30', 'lookahead-told', 'lookahead-nu0', 'lookahead-ratio',
                 'lookahead-pmodel', 'lookahead-pmodel-ratio', 'bayes-regret',
                 'bayes-regret-ratio', 'lookahead-est-ratio', 'lookahead-told-est-ratio',
                 'lookahead-told-all', 'lookahead-wide')
LOOKAHEAD_METHODS = (DEFAULT_METHOD,) + STUDY_METHODS      # every name LookaheadLearner serves
ALL_METHODS = BANK_METHODS + SAMPLE_METHODS + (DEFAULT_METHOD,)   # the public face
