"""
The query summary (short YAML in ``std_msgs/String``) and the one-line status text.

Both are YAML so a person reads them with ``ros2 topic echo --field data`` and a program parses
them with ``parse_summary`` / ``parse_status`` (``limits.read_yaml``: bounded ``yaml.safe_load``).
"""

from __future__ import annotations

from typing import Any, Mapping, Optional, Sequence

import numpy as np
from std_msgs.msg import String
import yaml

from .limits import (bounded_int, finite_float, MAX_ID_DIGITS, MAX_STATUS_CHARS,
                     MAX_SUMMARY_CHARS, read_yaml)


def answer_command(topic: str = '/query/answer', answer: str = 'A') -> str:
    """Return the exact shell command that answers from anywhere on the ROS graph."""
    return f'ros2 topic pub --once {topic} std_msgs/msg/String "{{data: {answer}}}"'


def rejection_hint(topic: str, query_id: Optional[int]) -> str:
    """
    Say how to answer after a rejected answer: the id-qualified command for the open query.

    With no open query (the session is done) there is nothing to answer, and the hint says so.
    """
    if query_id is None:
        return 'the session is finished: nothing is open to answer'
    return f'answer query {int(query_id)} with {answer_command(topic, f"{int(query_id)} A")}'


def _nonzero(names: Sequence[str], f: np.ndarray, decimals: int) -> dict[str, float]:
    return {n: round(float(v), decimals) for n, v in zip(names, f) if abs(v) > 0.0}


def query_summary(query_id: int, iteration: int, max_iterations: int, names: Sequence[str],
                  features_a: np.ndarray, features_b: np.ndarray,
                  answer_topic: str = '/query/answer', stamp: Optional[float] = None,
                  decimals: int = 3, equal_answers: Optional[bool] = None) -> String:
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
    if equal_answers is not None:              # the learner takes "about the same" answers
        doc['equal_answers'] = bool(equal_answers)
    doc['A'] = _nonzero(names, fa, decimals)
    doc['B'] = _nonzero(names, fb, decimals)
    doc['differs'] = differs
    doc['answer_with'] = answer_command(answer_topic, 'A')
    doc['answer_this_query_only'] = answer_command(answer_topic, f'{int(query_id)} A')
    text = dump_yaml(doc, default_flow_style=None, width=1000)
    return String(data=text)


def parse_summary(msg: String) -> dict[str, Any]:
    """
    Parse a summary back to a dict; raise ``ValueError`` if it is not a summary.

    The text is read by ``limits.read_yaml`` (capped at ``MAX_SUMMARY_CHARS``, nesting at
    ``MAX_YAML_DEPTH``, no aliases, finite numbers only). A summary names an open query
    (``query_id`` an int >= 0, ``stamp`` a number if given) or says the session is done
    (``query_id: null`` with ``state: done``); nothing else is one. Its counts (``iteration``,
    ``max_iterations``, ``iterations``) are integers >= 0 when given.
    """
    doc = read_yaml(msg.data, 'summary', MAX_SUMMARY_CHARS)
    if not isinstance(doc, dict) or 'query_id' not in doc:
        raise ValueError('summary must be a mapping with a query_id')
    qid = doc['query_id']
    if qid is None:
        if doc.get('state') != 'done':
            raise ValueError('a summary without a query_id must say state: done')
    elif isinstance(qid, bool) or not isinstance(qid, int) or qid < 0:
        raise ValueError(f'summary query_id must be an integer >= 0, got {qid!r:.40}')
    stamp = doc.get('stamp')
    if stamp is not None and (isinstance(stamp, bool) or not isinstance(stamp, (int, float))):
        raise ValueError(f'summary stamp must be a number, got {stamp!r:.40}')
    _counts(doc, 'summary', ('iteration', 'max_iterations', 'iterations'))
    return doc


def parse_status(msg: String) -> dict[str, Any]:
    """
    Parse the learner's ``query/status`` line to a dict; raise ``ValueError`` if it is not one.

    Read by ``limits.read_yaml`` (``MAX_STATUS_CHARS``); a status is a mapping whose counts
    (``iteration``, ``max_iterations``, ``accepted``, ``rejected``, ``dropped``, ...) are
    integers >= 0 when given, and whose ``open_regret`` is a finite number or null.
    """
    doc = read_yaml(msg.data, 'status', MAX_STATUS_CHARS)
    if not isinstance(doc, dict):
        raise ValueError('status must be a YAML mapping')
    _counts(doc, 'status', ('iteration', 'max_iterations', 'accepted', 'rejected', 'dropped',
                            'heartbeat', 'pair'))
    if doc.get('open_regret') is not None:
        finite_float(doc['open_regret'], 'status open_regret')
    if doc.get('query_id') is not None:
        bounded_int(doc['query_id'], 'status query_id')
    return doc


def _counts(doc: Mapping[str, Any], what: str, keys: Sequence[str]) -> None:
    for key in keys:
        if doc.get(key) is not None:
            bounded_int(doc[key], f'{what} {key}')


def query_id_of(tag: str, word: str = 'query') -> int:
    """
    Return the id of a ``'<word> <id>'`` tag such as ``'query 4'``; raise ``ValueError``.

    The id must be ASCII digits (``'query ²'`` is refused) of at most ``MAX_ID_DIGITS``.
    """
    parts = str(tag).split(' ')
    if (len(parts) != 2 or parts[0] != word or not parts[1].isascii()
            or not parts[1].isdigit() or len(parts[1]) > MAX_ID_DIGITS):
        shown = tag if len(tag) <= 40 else tag[:37] + '...'
        raise ValueError(f"label must be '{word} <id>' with at most {MAX_ID_DIGITS} digits, "
                         f'got {shown!r}')
    return int(parts[1])


def summary_agrees(doc: Mapping[str, Any], names: Sequence[str], features: np.ndarray,
                   decimals: int = 3) -> bool:
    """
    Return True when the summary's ``A`` and ``B`` are the two feature rows, as rounded.

    Features and summary are published together by the learner; a features message that
    disagrees with the summary of the same query did not come from it.
    """
    f = np.asarray(features, dtype=float)
    for key, row in zip(('A', 'B'), f):
        shown = doc.get(key)
        if not isinstance(shown, dict) or shown != _nonzero(names, row, decimals):
            return False
    return True


def status_line(fields: Mapping[str, Any]) -> String:
    """Format a one-line flow-style YAML mapping, e.g. ``{state: asking, iteration: 3}``."""
    clean = {k: (round(float(v), 6) if isinstance(v, (float, np.floating)) else v)
             for k, v in fields.items()}
    text = dump_yaml(clean, default_flow_style=True, width=100000)
    return String(data=text.strip())


# libyaml's emitter when PyYAML has it: the same text as SafeDumper, about 4x faster (the
# summary and status of every answer were a third of the learner's answer -> query time)
_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)


def dump_yaml(doc: Any, **style: Any) -> str:
    """Return ``yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, **style)``, fast."""
    return yaml.dump(doc, Dumper=_DUMPER, sort_keys=False, allow_unicode=True, **style)
