"""
Robot-given start-goal pairs in the session journal: the lines a live pair writes, their replay.

ROS-free. When a goal opens a pair, the learner journals a ``pair`` line (``opened``: start,
goal, a digest of the map and zones it was planned on, and ``bank_key`` of the bank planned for
it); each answer and undo on the pair is a ``pair_answer`` / ``pair_undo`` line (``answered``,
``undone``) with the query id, the bank weights shown as A and B and their path keys, as the
plain session's lines have. ``restore`` replays them on contexts seeded with the plain
session's answers: every pair is planned again for the same weights on the current map, must
give the same bank, and every answer must be the query asked at that point; the first line that
does not fit raises ``JournalError`` naming it, and the caller keeps nothing of the replay.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np
from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.journal import (bank_key, digest, Entry, entry_of, JournaledPair,
                                            JournalError, PairEntry, path_key)
from pref_learning_ros.core.queries import Answer
from pref_learning_ros.environments.map.contexts import PairContexts
from pref_learning_ros.environments.map.scenario import MapScenario

__all__ = ['answered', 'map_key', 'opened', 'plan_bank', 'restore', 'undone']


def map_key(scenario: MapScenario) -> str:
    """Return a digest of the scenario's map (geometry and occupancy) and zones."""
    g = scenario.grid
    head = np.array([g.width, g.height, g.resolution, *g.origin], dtype=float)
    return digest(np.concatenate([head, np.ravel(g.values), np.ravel(scenario.zone_of)]))


def plan_bank(scenario: MapScenario, weights: np.ndarray, start: Sequence[float],
              goal: Sequence[float]) -> Bank:
    """Plan ``weights`` from ``start`` to ``goal`` on the scenario's map (``ValueError``)."""
    planner = scenario.planner_for(tuple(start), tuple(goal))
    return Bank.build(weights, planner.optimal_paths(weights), planner.sense)


def opened(pair: int, start: Sequence[float], goal: Sequence[float], bank: Bank,
           scenario: MapScenario, now: float, source: str) -> PairEntry:
    """Return the ``pair`` line of robot-given pair ``pair``, planned as ``bank``."""
    return PairEntry('pair', int(pair), tuple(float(v) for v in start),
                     tuple(float(v) for v in goal), bank_key(bank), map_key(scenario), now,
                     source)


def answered(contexts: PairContexts, query_id: Optional[int], choice: int, now: float,
             source: str) -> Entry:
    """Return the ``pair_answer`` line of an answer, before it is applied (``ValueError``)."""
    q = contexts.check(query_id, choice)
    return entry_of('pair_answer', Answer(q.id, q.i, q.j, choice), contexts.bank, now, source)


def undone(contexts: PairContexts, query_id: Optional[int], now: float, source: str) -> Entry:
    """Return the ``pair_undo`` line of an undo, before it is applied (``ValueError``)."""
    last = contexts.check_undo(query_id)
    a = contexts.learner.history[-1]             # the same answer, as bank weights
    return entry_of('pair_undo', Answer(last.query_id, a.i, a.j, a.choice), contexts.bank, now,
                    source)


def restore(contexts: PairContexts, scenario: MapScenario,
            pairs: Sequence[JournaledPair]) -> int:
    """
    Re-open every journaled pair on ``contexts`` and replay its lines; return how many.

    ``contexts`` holds the plain session's answers (``PairContexts.seed``). Raises
    ``JournalError`` naming the first pair or line that does not fit the current map and
    planner; ``contexts`` is then half-replayed and must be dropped.
    """
    steps = 0
    for jp in pairs:
        e = jp.entry
        pair = f'journaled pair {e.pair} (goal ({e.goal[0]:.2f}, {e.goal[1]:.2f})'
        where = f'{pair}, opened on line {jp.line})'
        try:
            bank = plan_bank(scenario, contexts.weights, e.start, e.goal)
        except ValueError as exc:
            raise JournalError(f'line {jp.line}: {pair}) cannot be planned on this map: '
                               f'{exc}') from None
        if bank_key(bank) != e.bank_key:
            now = map_key(scenario)
            why = (f'it was planned on map {e.map_key}, the map is now {now}'
                   if now != e.map_key else 'the same map: the planner or its settings differ')
            raise JournalError(f'line {jp.line}: {pair}) does not fit: its paths are not the '
                               f'paths planned now ({why})')
        contexts.open_context(bank)
        if contexts.active != e.pair:
            raise JournalError(f'line {jp.line}: {pair}) opens as pair {contexts.active}')
        keys = [path_key(p.features) for p in bank.paths]
        for line, s in jp.steps:
            _step(contexts, s, keys, f'line {line}', where)
            steps += 1
    return steps


def _step(c: PairContexts, s: Entry, keys: list[str], line: str, where: str) -> None:
    """Replay one ``pair_answer`` or ``pair_undo`` line (``JournalError``: it does not fit)."""
    if s.kind == 'pair_undo':
        try:
            c.check_undo(s.query_id)
        except ValueError as exc:
            raise JournalError(f'{line}: undo of query {s.query_id} on {where} does not '
                               f'replay: {exc}') from None
        c.undo(s.query_id)
        return
    q: Any = c.current
    if q is None or (q.id, q.i, q.j) != (s.query_id, s.i, s.j):
        raise JournalError(f'{line}: answer to query {s.query_id} on {where} does not replay: '
                           f'the learner now asks {q}')
    po = c.bank.path_of
    if (keys[po[s.i]], keys[po[s.j]]) != (s.key_a, s.key_b):
        raise JournalError(f'{line}: answer to query {s.query_id} on {where}: its paths are '
                           'not the paths of this pair')
    c.submit(s.query_id, s.choice)
