"""
When a session may stop early, and what the stop promises, in words (issue 23).

The project's learner (``lookahead``) stops at threshold τ once the posterior probability that
its path's error exceeds τ is below ``STOP_CHANCE`` (``LookaheadLearner.exceed_probability``,
over weights, temperatures and lapse rates): "at most 1 in 10 chance the path is more than
τ worse than your best". The learner study checks that promise on the simulated users
(``reports/learners/report.md``). The paper's learners keep their figure: the largest
posterior-weighted regret still open (``open_regret``) below τ, which promises nothing.
"""

from __future__ import annotations

from typing import Any, Optional

from pref_learning_ros.core.lookahead_model import STOP_CHANCE


def promise_text(tau: float, chance: float = STOP_CHANCE) -> str:
    """Return the stop's promise in words: at most 1 in 10 chance … more than 5 % worse …."""
    return (f'at most 1 in {round(1 / chance):d} chance the path is more than '
            f'{100 * tau:g} % worse than your best')


def promise(learner: Any, tau: float) -> Optional[str]:
    """Return what stopping at ``tau`` promises with this learner, or None (no promise)."""
    if tau <= 0 or not hasattr(learner, 'exceed_probability'):
        return None
    return promise_text(tau)


def stop_reason(learner: Any, tau: float) -> Optional[str]:
    """Return why the learner may stop now at threshold ``tau`` (> 0), or None to go on."""
    if hasattr(learner, 'exceed_probability'):
        chance = learner.exceed_probability(tau)
        if chance < STOP_CHANCE:
            return (f'{promise_text(tau)} (posterior chance {chance:.3g} of a path error '
                    f'above {tau:g})')
        return None
    figure = learner.open_regret
    if figure < tau:
        return f'open regret {figure:.4g} below the stop threshold {tau:g}'
    return None
