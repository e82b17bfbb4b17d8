"""
The query summary (short YAML in ``std_msgs/String``) and the one-line status text.

Both are YAML so a person reads them with ``ros2 topic echo --field data`` and a program parses
them with ``yaml.safe_load``.
"""

from __future__ import annotations

from typing import Any, Mapping, Optional, Sequence

import numpy as np
from std_msgs.msg import String
import yaml


def answer_command(topic: str = '/query/answer', answer: str = 'A') -> str:
    """Return the exact shell command that answers from anywhere on the ROS graph."""
    return f'ros2 topic pub --once {topic} std_msgs/msg/String "{{data: {answer}}}"'


def _nonzero(names: Sequence[str], f: np.ndarray, decimals: int) -> dict[str, float]:
    return {n: round(float(v), decimals) for n, v in zip(names, f) if abs(v) > 0.0}


def query_summary(query_id: int, iteration: int, max_iterations: int, names: Sequence[str],
                  features_a: np.ndarray, features_b: np.ndarray,
                  answer_topic: str = '/query/answer', stamp: Optional[float] = None,
                  decimals: int = 3) -> String:
    """Short YAML: id, iteration, each path's non-zero features, what differs, how to answer."""
    fa = np.asarray(features_a, dtype=float)
    fb = np.asarray(features_b, dtype=float)
    differs = {n: [round(float(a), decimals), round(float(b), decimals)]
               for n, a, b in zip(names, fa, fb) if round(float(a - b), decimals) != 0.0}
    doc: dict[str, Any] = {
        'query_id': int(query_id),
        'iteration': int(iteration),
        'max_iterations': int(max_iterations),
    }
    if stamp is not None:
        doc['stamp'] = round(float(stamp), 9)
    doc['A'] = _nonzero(names, fa, decimals)
    doc['B'] = _nonzero(names, fb, decimals)
    doc['differs'] = differs
    doc['answer_with'] = answer_command(answer_topic, 'A')
    doc['answer_this_query_only'] = answer_command(answer_topic, f'{int(query_id)} A')
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=1000)
    return String(data=text)


def parse_summary(msg: String) -> dict[str, Any]:
    """Parse a summary back to a dict; raise ``ValueError`` if it is not a summary."""
    try:
        doc = yaml.safe_load(msg.data)
    except yaml.YAMLError as exc:
        raise ValueError(f'summary is not YAML: {exc}') from None
    if not isinstance(doc, dict) or 'query_id' not in doc:
        raise ValueError('summary must be a mapping with a query_id')
    return doc


def status_line(fields: Mapping[str, Any]) -> String:
    """Format a one-line flow-style YAML mapping, e.g. ``{state: asking, iteration: 3}``."""
    clean = {k: (round(float(v), 6) if isinstance(v, (float, np.floating)) else v)
             for k, v in fields.items()}
    text = yaml.safe_dump(clean, sort_keys=False, default_flow_style=True, width=100000)
    return String(data=text.strip())
