"""
Simulated answers derived from (seed, run, query content), not from a stream position.

A simulated user that draws its answers from one random stream must see every query exactly
once and in order: a restarted proxy or learner would shift the stream and the session would
diverge. Here the uniform number behind each answer is a pure function of the base seed, the
run, the query id and the two paths' feature vectors, so either node can restart at any
moment and the same query always gets the same answer. ``run_once(..., derived=True)`` uses the
same derivation, so a ROS session still equals a core run answer for answer.
"""

from __future__ import annotations

import hashlib

import numpy as np
from pref_learning_ros.core.model import utility
from pref_learning_ros.core.users import SimulatedUser

_DOMAIN = b'pref_learning_ros.derived_answer.v1'


def answer_uniform(seed: int, run: int, query_id: int, features_a: np.ndarray,
                   features_b: np.ndarray) -> float:
    """Return the uniform [0, 1) draw behind the answer to this query (pure, deterministic)."""
    h = hashlib.sha256(_DOMAIN)
    h.update(np.array([seed, run, query_id], dtype='<i8').tobytes())
    h.update(np.ascontiguousarray(np.asarray(features_a, dtype='<f8')).tobytes())
    h.update(np.ascontiguousarray(np.asarray(features_b, dtype='<f8')).tobytes())
    words = np.frombuffer(h.digest(), dtype='<u4')
    return float(np.random.default_rng(np.random.SeedSequence(words.tolist())).random())


def derived_choice(user: SimulatedUser, seed: int, run: int, query_id: int,
                   features_a: np.ndarray, features_b: np.ndarray, equal: bool = True) -> int:
    """
    Return 0 (A) or 1 (B): A when the derived uniform falls below the user's P(A).

    A user with ``indifference`` δ > 0 answers 2, "about the same", when the two utilities
    differ by less than δ (as ``SimulatedUser.choose``), unless ``equal`` is False (the learner
    does not take such answers): then it answers A or B as a user with δ = 0 would.
    """
    u = answer_uniform(seed, run, query_id, features_a, features_b)
    if equal and user.indifference > 0:
        u_a, u_b = (float(utility(f, user.weights, user.sense)) for f in (features_a, features_b))
        if abs(u_a - u_b) < user.indifference:
            return 2
    return 0 if u < user.prob_a(features_a, features_b) else 1
