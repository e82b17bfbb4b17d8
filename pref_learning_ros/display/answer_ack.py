"""
Whether the learner took an answer a client sent: its ``query/status`` acknowledges or refuses.

ROS-free, shared by the console and the terminal operator. After a client publishes
``<id> <word>`` it waits on a ``ConsoleState`` that holds the learner's latest ``status`` and
the liveliness verdict ``learner``: the learner acknowledges with ``ack: '<id>:<letter>'`` and
a larger ``accepted`` count, refuses with a larger ``rejected`` count and the reason in
``last``, or goes away (liveliness lapses, or a new ``instance`` starts). Whatever happens, the
client is told; an answer is never dropped in silence.
"""

from __future__ import annotations

from dataclasses import dataclass
import time
from typing import Any, Mapping, Optional

from pref_learning_ros.display.console_server import AnswerRefused, ConsoleState

LETTER = {'A': 'A', 'B': 'B', 'same': '=', 'undo': 'undo'}   # the status's ack letters
ACK_TIMEOUT_S = 5.0
GRACE_S = 0.5               # a liveliness lapse shorter than this is not a learner gone

TAKEN, REFUSED, GONE, UNANSWERED = 'taken', 'refused', 'gone', 'unanswered'


@dataclass(frozen=True)
class Sent:
    """One published answer and the learner's counters when it went out."""

    text: str                 # '<id> A', '<id> same', '<id> undo'
    ack: str                  # the status's ack for it: '<id>:A', '<id>:=', '<id>:undo'
    instance: Any
    accepted: int
    rejected: int


def sent(text: str, status: Mapping[str, Any]) -> Sent:
    """Record ``text`` (``'<id> <word>'``) as sent now, against the learner's ``status``."""
    qid, word = text.split()
    return Sent(text, f'{qid}:{LETTER[word]}', status.get('instance'),
                _count(status, 'accepted'), _count(status, 'rejected'))


def _count(status: Mapping[str, Any], key: str) -> int:
    try:
        return int(status.get(key) or 0)
    except (TypeError, ValueError, OverflowError):
        return 0


def outcome(s: Sent, doc: Mapping[str, Any]) -> Optional[tuple[str, str]]:
    """Return ``(kind, message)`` once the page state ``doc`` settles the answer, else None."""
    learner = doc.get('learner') or {}
    status = doc.get('status') or {}
    if learner.get('alive') is False:
        return GONE, (f'the learner stopped before it took your answer {s.text!r} '
                      f"({learner.get('reason', 'gone')}); it will ask again when it is back")
    if s.instance is not None and status.get('instance') not in (None, s.instance):
        return GONE, (f'the learner restarted before it took your answer {s.text!r}; answer '
                      'the query it asks now')
    if _count(status, 'accepted') > s.accepted and status.get('ack') == s.ack:
        return TAKEN, f'the learner took {s.text!r}'
    if _count(status, 'rejected') > s.rejected and repr(s.text) in str(status.get('last', '')):
        return REFUSED, f"the learner refused it: {status.get('last')}"
    return None


def wait_outcome(state: ConsoleState, s: Sent, timeout: float = ACK_TIMEOUT_S,
                 grace: float = GRACE_S) -> tuple[str, str]:
    """
    Wait (in a thread other than the one that updates ``state``) for ``outcome``.

    A liveliness lapse counts once it has lasted ``grace`` seconds (a loaded machine can
    delay the learner's liveliness for a moment without the learner being gone).
    """
    end = time.monotonic() + timeout
    version, doc = state.snapshot()
    lapsed: Optional[float] = None
    while True:
        got = outcome(s, doc)
        now = time.monotonic()
        if got is not None and got[0] == GONE and (doc.get('learner') or {}).get(
                'alive') is False:
            lapsed = now if lapsed is None else lapsed
            if now - lapsed < grace:
                version, doc = state.wait(version, min(grace - (now - lapsed), end - now))
                continue
        elif got is None:
            lapsed = None
        if got is not None:
            return got
        left = end - time.monotonic()
        if left <= 0 or state.closed:
            return UNANSWERED, (f'the learner has not acknowledged {s.text!r} after '
                                f'{timeout:g} s; it may not have been taken: look at the '
                                'query shown and answer again if it is still open')
        version, doc = state.wait(version, left)


def check_learner(state: ConsoleState, grace: float = 0.5) -> None:
    """
    Raise ``AnswerRefused`` (503) when the learner is gone: nothing is sent then.

    A lapse that ends within ``grace`` seconds (a loaded machine can delay the learner's
    liveliness) does not refuse the answer.
    """
    end = time.monotonic() + grace
    version, doc = state.snapshot()
    while (doc.get('learner') or {}).get('alive') is False:
        left = end - time.monotonic()
        if left <= 0 or state.closed:
            reason = doc['learner'].get('reason') or 'the learner is not running'
            raise AnswerRefused(f'not sent: {reason}; answer again when it is back', 503)
        version, doc = state.wait(version, left)
