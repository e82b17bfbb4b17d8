"""
The learning core: numpy, scipy and numba (optional), no ROS, no environment, no experiment.

``model`` (the utility convention, paths, weight spaces), ``bank`` (Ω and the regret formula),
``queries`` (a question and its answer), ``learning`` (the p-model posterior and maximum-regret
selection: the paper's learner), ``lookahead`` (the default learner) and ``lookahead_kernels``
(its Davidson kernels and per-pair cache), ``carry`` (answers carried to another bank of the
same Ω as feature rows), ``mh``, ``mh_compiled`` (its numba walk) and ``sample_learning`` (MH
samples: Entropy, volume removal, regret over samples), ``methods`` (every learner by name),
``users`` (simulated users), ``metrics``, ``session`` (a budgeted session), ``journal`` and
``derived_answers`` (durable sessions), ``blas_threads``.
"""
