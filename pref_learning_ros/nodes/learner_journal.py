"""
The learner node's session journal: open it at start-up, resume it once Ω is built.

Kept apart from ``learner_node`` (the node stays a thin layer of callbacks). The journal is on
by default: ``session: auto`` names it after what identifies the session (``derived_name``), a
given name overrides that, ``''`` turns it off with a warning. Opening it takes the session's
lock (a second learner on it refuses to start) and accounts for every acknowledged record; a
damaged journal refuses to start with its own exit code (``journal_repair`` goes on with the
readable records and says how many were lost). Resuming replays the plain session's answers
(``core.journal.replay_into``), then, on a map scenario, the robot-given start-goal pairs with
their answers and undos (``NavOutputs.restore``); a misfit fails the node without asking
(docs/reliability.md).
"""

from __future__ import annotations

import hashlib
import json
import re
from typing import Any, Optional

from pref_learning_ros.core.journal import (default_folder, digest, identity, Journal,
                                            journal_path, JournalError, replay_into)

AUTO = 'auto'              # the session parameter's default: a name derived from the set-up
OFF_WARNING = ("session '': no journal is kept, answers given so far are lost if the learner "
               "stops (leave session at 'auto' or give a name to keep them)")


def derived_name(ident: dict[str, Any], node: str = '/learner') -> str:
    """
    Return the session name of a set-up: ``<scenario>-s<seed>-r<run>-<method>-<digest>``.

    The digest (8 hex) covers the whole identity (features, |Ω|, p, form, Ω's weights) and the
    learner's fully qualified node name, so two set-ups, or two learners in other namespaces,
    never share a name; the same learner restarted with the same set-up gets the same one.
    """
    scen = re.sub(r'[^A-Za-z0-9_.-]', '_', str(ident['scenario'])).lstrip('._-')[:20]
    tag = hashlib.sha256(json.dumps([ident, node], sort_keys=True).encode()).hexdigest()[:8]
    head = f"{scen or 'scenario'}-s{ident['seed']}-r{ident['run']}-{ident['method']}"
    return f'{head[:55]}-{tag}'


def open_journal(node: Any) -> Optional[Journal]:
    """Open (or start) the node's session journal; a bad one refuses to start, clearly."""
    name = node.cfg['session']
    node.replayed, node.lost = 0, 0
    if not name:
        node.get_logger().warning(OFF_WARNING)
        return None
    ident = identity(scenario=node.scenario.name, features=list(node.names),
                     seed=node.seed, run=node.run, bank_size=node.bank_size, p=node.p,
                     method=node.method, form=node.form, weights=digest(node.weights))
    auto = name == AUTO
    if auto:
        name = node.cfg['session'] = derived_name(ident, node.get_fully_qualified_name())
    folder = node.cfg['journal_folder'] or default_folder()
    repair = bool(node.cfg['journal_repair'])
    j = Journal.open(journal_path(folder, name), ident, repair)
    if auto and not j.pairs and len(j.answers) >= node.max_iterations:
        moved = j.archive()                  # a finished derived session: keep it, start anew
        node.get_logger().info(f'session {name!r} had finished ({len(j.answers)} answers): '
                               f'kept as {moved}; a new session starts')
        j = Journal.open(journal_path(folder, name), ident, repair)
    pairs = j.pairs
    if (j.answers or pairs) and node.history_in:
        j.close()
        raise JournalError(f'session {name!r} already holds {len(j.answers)} answers and '
                           f'{len(pairs)} robot-given pairs: give either history or a session '
                           'to resume, not both')
    node.lost = j.recovery.lost
    node.get_logger().info(f'session {name!r}{" (derived)" if auto else ""}: journal {j.path} '
                           f'({len(j.answers)} answers'
                           f'{f", {len(pairs)} robot-given pairs" if pairs else ""} to resume; '
                           f'{j.recovery.text()})')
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
    node.replayed = n + sum(e.kind == 'pair_answer' for p in pairs for _, e in p.steps)
    return f'resumed session {node.cfg["session"]!r}: {n} journaled answers replayed' \
        f'{restored}, {j.recovery.text()}'


def journal_status(node: Any) -> dict[str, Any]:
    """Return the status keys of the journal: its session, answers replayed and lost."""
    if node.journal is None:
        return {'session': '', 'journal': 'off'}
    return {'session': node.cfg['session'], 'replayed': node.replayed, 'lost': node.lost}


def close_journal(node: Any) -> None:
    """Release the session (its lock) when the node is destroyed."""
    j, node.journal = getattr(node, 'journal', None), None
    if j is not None:
        j.close()
