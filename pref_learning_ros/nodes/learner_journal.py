"""
The learner node's session journal: open it at start-up, resume it once Ω is built.

Kept apart from ``learner_node`` (the node stays a thin layer of callbacks). Resuming replays
the plain session's answers first (``core.journal.replay_into``), then, on a map scenario, the
robot-given start-goal pairs with their answers and undos (``NavOutputs.restore``). Either
refuses a journal that does not fit with a ``JournalError`` naming the line; the node then
fails without asking (docs/reliability.md).
"""

from __future__ import annotations

from typing import Any, Optional

from pref_learning_ros.core.journal import (default_folder, digest, identity, Journal,
                                            journal_path, JournalError, replay_into)


def open_journal(node: Any) -> Optional[Journal]:
    """Open (or start) the node's session journal; a bad one refuses to start, clearly."""
    name = node.cfg['session']
    if not name:
        return None
    folder = node.cfg['journal_folder'] or default_folder()
    ident = identity(scenario=node.scenario.name, features=list(node.names),
                     seed=node.seed, run=node.run, bank_size=node.bank_size, p=node.p,
                     method=node.method, form=node.form, weights=digest(node.weights))
    j = Journal.open(journal_path(folder, name), ident)
    pairs = j.pairs
    if (j.answers or pairs) and node.history_in:
        raise JournalError(f'session {name!r} already holds {len(j.answers)} answers and '
                           f'{len(pairs)} robot-given pairs: give either history or a session '
                           'to resume, not both')
    node.get_logger().info(f'session {name!r}: journal {j.path} ({len(j.answers)} answers'
                           f'{f", {len(pairs)} robot-given pairs" if pairs else ""} to resume)')
    return j


def must_resume(journal: Optional[Journal]) -> bool:
    """Return whether the journal holds anything to replay once Ω is built."""
    return journal is not None and bool(journal.answers or journal.pairs)


def resume(node: Any) -> str:
    """Replay the journal on the fresh Ω: plain answers, then robot-given pairs, in order."""
    j, s = node.journal, node.session
    n = replay_into(s, j.answers, node.bank)
    pairs, restored = j.pairs, ''
    if pairs:
        if node.nav is None:
            raise JournalError(f'the journal holds {len(pairs)} robot-given start-goal pairs '
                               f'but {node.scenario.name} is not a map scenario')
        restored = '; ' + node.nav.restore(pairs, node.weights, node.bank, s.learner,
                                           s.iteration + 1)
    torn = '; a torn last line (never acknowledged) was dropped' if j.torn else ''
    return f'resumed session {node.cfg["session"]!r}: {n} journaled answers replayed' \
        f'{restored}, 0 lost{torn}'
