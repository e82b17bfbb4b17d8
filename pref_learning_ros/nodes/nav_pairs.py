"""
Small pieces of a robot-given pair's session shared by the learner and the planner node.

``weights_label`` / ``pair_of_label``: the learner labels the estimate it publishes on
``weights`` with the active pair's start and goal, so the planner plans ``plan`` for the pair the
operator is answering on, not for the scenario file's pair. ``show_done``: when a pair's session
asks nothing more, say so on ``query/summary`` and clear the query paths, as the plain session
does.
"""

from __future__ import annotations

from typing import Any, Optional

from msg_adapters import empty_path
from std_msgs.msg import String
import yaml

__all__ = ['pair_of_label', 'show_done', 'weights_label']


def weights_label(answers: int, pair: int, start: tuple, goal: tuple) -> str:
    """Return the ``weights`` label of an estimate on a robot pair: the planner reads the pair."""
    return (f'estimate {answers} pair {pair} start {start[0]:.6f} {start[1]:.6f} '
            f'{start[2]:.6f} goal {goal[0]:.6f} {goal[1]:.6f}')


def pair_of_label(label: str) -> Optional[tuple[tuple, tuple]]:
    """Return ``(start, goal)`` of a ``weights_label`` (None: the label names no robot pair)."""
    words = label.split()
    if 'start' not in words or 'goal' not in words:
        return None
    try:
        i, j = words.index('start'), words.index('goal')
        start, goal = tuple(float(v) for v in words[i + 1:i + 4]), \
            tuple(float(v) for v in words[j + 1:j + 3])
    except ValueError:
        return None
    return (start, goal) if len(start) == 3 and len(goal) == 2 else None


def show_done(node: Any, reason: str, answers: int) -> None:
    """Publish the end of asking (``state: done``, the reason) and empty query paths."""
    if getattr(node, 'summary_pub', None) is None:
        return
    done = {'query_id': None, 'state': 'done', 'reason': reason, 'iterations': answers}
    node.summary_pub.publish(String(data=yaml.safe_dump(done, sort_keys=False)))
    for pub in (node.path_a_pub, node.path_b_pub):
        pub.publish(empty_path(node.get_clock().now().to_msg(), node.frame_id))
