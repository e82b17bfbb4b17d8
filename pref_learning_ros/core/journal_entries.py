"""
The journal's entries: an answer or undo of the plain session, a robot-given pair and its commands.

ROS-free; ``core.journal`` writes and reads them (docs/reliability.md). ``_entry`` checks a
record read back (or about to be written) field by field; ``_misplaced`` checks its place.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Iterable, Optional, Sequence

import numpy as np
from pref_learning_ros.core.journal_file import JournalError

VERSION = 3                          # the version this code writes
# the plain session's commands; 'cancel' (a LearnPreference goal canceled at that query) is a
# record only: replay ignores it, a resumed learner asks again
KINDS = ('answer', 'undo', 'cancel')
PAIR_KINDS = ('pair', 'pair_answer', 'pair_undo')   # robot-given pairs (version 2 on)
ANSWER_KINDS = ('answer', 'pair_answer')


@dataclass(frozen=True)
class Entry:
    """One journal line: an accepted answer, or the undo of the last one."""

    kind: str                      # 'answer', 'undo'; on a robot-given pair 'pair_answer', ...
    query_id: int
    choice: int = -1               # answer: 0 A, 1 B, 2 about the same; undo: -1
    i: int = -1                    # answer: the bank weights of path A and path B
    j: int = -1
    key_a: str = ''                # answer: path_key of path A and path B (checked on resume)
    key_b: str = ''
    time: float = 0.0              # wall clock (s since the epoch) when it was accepted
    source: str = ''               # who sent it (topic, publisher), free text


@dataclass(frozen=True)
class PairEntry:
    """A robot-given start-goal pair opened: its poses and what was planned for it."""

    kind: str                      # 'pair'
    pair: int                      # its context number: 1 for the first robot-given pair, ...
    start: tuple[float, ...]       # start pose (x, y, yaw), map frame
    goal: tuple[float, ...]        # goal position (x, y)
    bank_key: str                  # ``bank_key`` of the bank planned for it (checked on resume)
    map_key: str                   # digest of the map and zones it was planned on
    time: float = 0.0
    source: str = ''


@dataclass(frozen=True)
class JournaledPair:
    """A robot-given pair read back: its opening and its answers and undos, with line numbers."""

    entry: PairEntry
    line: int                                      # journal line of the opening (header: 1)
    steps: list[tuple[int, Entry]] = field(default_factory=list)   # (line, pair_answer/undo)


def check_entry(doc: Any, where: str, version: int = VERSION) -> Entry | PairEntry:
    kind = doc.get('kind') if isinstance(doc, dict) else None
    if kind not in KINDS + PAIR_KINDS:
        raise JournalError(f'{where}: not a journal entry')
    if kind in PAIR_KINDS and version < 2:
        raise JournalError(f'{where}: a {kind!r} entry in a version-{version} journal (robot-'
                           'given pairs are journaled from version 2 on)')
    if kind == 'pair':
        return _pair_entry(doc, where)
    try:
        e = Entry(**doc)
        if not isinstance(e.query_id, int) or e.query_id < 1:
            raise TypeError('query_id')
        if e.kind in ANSWER_KINDS and (e.choice not in (0, 1, 2) or e.i < 0 or e.j < 0):
            raise TypeError('choice, i or j')
    except TypeError as exc:
        raise JournalError(f'{where}: bad journal entry ({exc})') from None
    return e


def _pair_entry(doc: dict, where: str) -> PairEntry:
    try:
        e = PairEntry(**doc)
        start, goal = (tuple(float(v) for v in xs) for xs in (e.start, e.goal))
        if len(start) != 3 or len(goal) != 2 or not np.all(np.isfinite(start + goal)):
            raise TypeError('start must be (x, y, yaw) and goal (x, y), finite')
        if isinstance(e.pair, bool) or not isinstance(e.pair, int) or e.pair < 1:
            raise TypeError('pair')
        if not (isinstance(e.bank_key, str) and isinstance(e.map_key, str)):
            raise TypeError('bank_key or map_key')
    except (TypeError, ValueError) as exc:
        raise JournalError(f'{where}: bad journal entry ({exc})') from None
    return replace(e, start=start, goal=goal)


def misplaced(pairs: int, e: Entry | PairEntry) -> Optional[str]:
    """Return why ``e`` cannot follow a journal that opened ``pairs`` pairs (None: it can)."""
    if e.kind in KINDS and pairs:
        return f'a plain-session {e.kind!r} after robot-given pair {pairs} was opened'
    if e.kind in PAIR_KINDS[1:] and not pairs:
        return f'a {e.kind!r} before any robot-given pair was opened'
    if e.kind == 'pair' and e.pair != pairs + 1:
        return f'robot-given pair {e.pair} opened after pair {pairs} (expected {pairs + 1})'
    return None


def effective(entries: Iterable[Entry | PairEntry]) -> list[Entry]:
    """Return the plain session's answers that stand after applying every undo in order."""
    out: list[Entry] = []
    for e in entries:
        if e.kind == 'answer':
            out.append(e)
        elif e.kind == 'undo' and out:
            out.pop()
    return out


def pair_log(entries: Sequence[Entry | PairEntry]) -> list[JournaledPair]:
    """Return the robot-given pairs in order, each with every answer and undo given on it."""
    out: list[JournaledPair] = []
    for n, e in enumerate(entries, start=2):          # entry k is line k + 2 (header: 1)
        if e.kind == 'pair':
            out.append(JournaledPair(e, n))
        elif e.kind in PAIR_KINDS and out:
            out[-1].steps.append((n, e))
    return out
