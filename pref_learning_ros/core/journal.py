"""
The durable session: an append-only journal of accepted answers (and undos), one JSON a line.

ROS-free. The learner writes each accepted answer here (write, flush, fsync) *before* it
acknowledges it, so a learner killed at any moment restarts with every acknowledged answer.
The first line is a header naming what the answers belong to (scenario, seed, run, |Ω|, p,
method, form and a digest of Ω's weights); a journal of another session set-up is refused with
an error that names the differing keys. A torn last line (a write cut short by a kill) is
detected, ignored and cut off before the next append; any other unreadable line is an error.

Version 2 adds the robot-given start-goal pairs of a map session: a ``pair`` line when a pair
opens (``PairEntry``: its poses and digests of its map and paths), then ``pair_answer`` and
``pair_undo`` lines (``Entry``) for the commands on it. Every plain-session line comes before the
first pair (once a pair is open, answers go to pairs). A version-1 journal (plain lines only)
still opens; its header is rewritten as version 2 (whole or not at all) just before its first
pair line, so a journal older code can read stays readable until it holds what that code would
drop.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
import hashlib
import json
import os
from pathlib import Path
import re
from typing import Any, Iterable, Mapping, Optional, Sequence, TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:                      # annotations only: the journal needs no learner
    from pref_learning_ros.core.bank import Bank
    from pref_learning_ros.core.learning import Answer
    from pref_learning_ros.core.session import Session

FORMAT = 'pref_learning_ros.journal'
VERSION = 2                          # the version this code writes
READS = (1, 2)                       # 1: the plain session only; 2: robot-given pairs too
ENV_FOLDER = 'PREF_LEARNING_STATE'
_SESSION_NAME = re.compile(r'^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$')
# the plain session's commands; 'cancel' (a LearnPreference goal canceled at that query) is a
# record only: replay ignores it, a resumed learner asks again
KINDS = ('answer', 'undo', 'cancel')
PAIR_KINDS = ('pair', 'pair_answer', 'pair_undo')   # robot-given pairs (version 2)
_ANSWERS = ('answer', 'pair_answer')


class JournalError(ValueError):
    """A journal that cannot be used: foreign, corrupt, or of another session set-up."""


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


def default_folder() -> Path:
    """Return ``$PREF_LEARNING_STATE``, else ``$XDG_STATE_HOME`` or ``~/.local/state``, + name."""
    env = os.environ.get(ENV_FOLDER)
    if env:
        return Path(env).expanduser()
    base = os.environ.get('XDG_STATE_HOME') or os.path.join('~', '.local', 'state')
    return Path(base).expanduser() / 'pref_learning_ros'


def journal_path(folder: os.PathLike | str, session: str) -> Path:
    """Return ``<folder>/<session>.journal``; the name is checked so it cannot leave the folder."""
    if not isinstance(session, str) or not _SESSION_NAME.match(session):
        raise JournalError(f'session name must be 1-64 of letters, digits, _ . - (not starting '
                           f'with . _ or -), got {session!r}')
    return Path(folder).expanduser() / f'{session}.journal'


def digest(array: np.ndarray) -> str:
    """Return a short stable digest of a float array (its little-endian float64 bytes)."""
    data = np.ascontiguousarray(np.asarray(array, dtype='<f8')).tobytes()
    return hashlib.sha256(data).hexdigest()[:16]


def path_key(features: np.ndarray) -> str:
    """Return a path's key: the digest of its features (Ω's paths are distinct by features)."""
    return digest(features)


def bank_key(bank: 'Bank') -> str:
    """Return a bank's key: the digest of its distinct paths' features and each weight's path."""
    return digest(np.concatenate([np.ravel(bank.features), np.asarray(bank.path_of, float)]))


def _line(doc: Mapping[str, Any]) -> bytes:
    return (json.dumps(doc, sort_keys=True, separators=(',', ':')) + '\n').encode()


def _entry(doc: Any, where: str, version: int = VERSION) -> Entry | PairEntry:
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
        if e.kind in _ANSWERS and (e.choice not in (0, 1, 2) or e.i < 0 or e.j < 0):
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


def _misplaced(pairs: int, e: Entry | PairEntry) -> Optional[str]:
    """Return why ``e`` cannot follow a journal that opened ``pairs`` pairs (None: it can)."""
    if e.kind in KINDS and pairs:
        return f'a plain-session {e.kind!r} after robot-given pair {pairs} was opened'
    if e.kind in PAIR_KINDS[1:] and not pairs:
        return f'a {e.kind!r} before any robot-given pair was opened'
    if e.kind == 'pair' and e.pair != pairs + 1:
        return f'robot-given pair {e.pair} opened after pair {pairs} (expected {pairs + 1})'
    return None


def _read(path: Path) -> tuple[dict[str, Any], list[Entry], int, bool]:
    """Parse a journal: header, entries, byte length of the good part, torn last line or not."""
    raw = path.read_bytes()
    lines = raw.split(b'\n')
    tail = lines.pop()                   # b'' when the file ends with a newline
    try:
        header = json.loads(lines[0]) if lines else None
    except (json.JSONDecodeError, UnicodeDecodeError):
        header = None
    if not isinstance(header, dict) or header.get('format') != FORMAT:
        raise JournalError(f'{path} is not a {FORMAT} file (foreign or corrupt header)')
    version = header.get('version')
    if version not in READS:
        raise JournalError(f'{path}: journal version {version!r}, this code reads versions '
                           f'{", ".join(map(str, READS))}')
    entries: list[Entry | PairEntry] = []
    good, pairs = len(lines[0]) + 1, 0
    for n, text in enumerate(lines[1:], start=2):
        try:
            doc = json.loads(text)
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise JournalError(f'{path}: line {n} is not JSON (corrupt journal)') from None
        e = _entry(doc, f'{path}: line {n}', version)
        problem = _misplaced(pairs, e)
        if problem:
            raise JournalError(f'{path}: line {n}: {problem} (corrupt journal)')
        pairs += e.kind == 'pair'
        entries.append(e)
        good += len(text) + 1
    return header, entries, good, bool(tail)


def mismatch(header: Mapping[str, Any], want: Mapping[str, Any]) -> list[str]:
    """Return the identity keys whose values differ between a journal header and ``want``."""
    return sorted(k for k in want if header.get(k) != want[k])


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


class Journal:
    """An open journal file; ``Journal.open`` creates it or reads it back."""

    def __init__(self, path: Path, header: dict[str, Any], entries: list[Entry | PairEntry],
                 torn: bool) -> None:
        self.path = path
        self.header = header
        self.entries = entries
        self.torn = torn                 # a torn last line was found (and cut off)

    @classmethod
    def open(cls, path: os.PathLike | str, identity: Mapping[str, Any]) -> 'Journal':  # noqa: A003
        """
        Open ``path`` for ``identity`` (JSON-ready mapping): resume it or start it.

        Raises ``JournalError`` (and touches nothing) for a foreign or corrupt file, or for a
        journal whose header differs from ``identity``.
        """
        path = Path(path)
        want = {k: identity[k] for k in sorted(identity)}
        if not path.exists():
            path.parent.mkdir(parents=True, exist_ok=True)
            header = {'format': FORMAT, 'version': VERSION, **want}
            _write_whole(path, _line(header))   # the header appears whole or not at all
            return cls(path, header, [], False)
        header, entries, good, torn = _read(path)
        bad = mismatch(header, want)
        if bad:
            shown = ', '.join(f'{k}: journal {header.get(k)!r} vs now {want[k]!r}' for k in bad)
            raise JournalError(f'{path} belongs to another session set-up ({shown}); use '
                               'another session name or remove the file')
        if torn:
            with open(path, 'r+b') as fh:
                fh.truncate(good)
                fh.flush()
                os.fsync(fh.fileno())
        return cls(path, header, entries, torn)

    def append(self, entry: Entry | PairEntry) -> None:
        """Write one entry durably (write, flush, fsync) before the caller acknowledges it."""
        _entry(asdict(entry), 'new entry')            # never write what cannot be read back
        problem = _misplaced(sum(e.kind == 'pair' for e in self.entries), entry)
        if problem:
            raise JournalError(f'new entry: {problem}')
        if entry.kind in PAIR_KINDS and self.header.get('version') != VERSION:
            self._upgrade()
        with open(self.path, 'ab') as fh:
            fh.write(_line(asdict(entry)))
            fh.flush()
            os.fsync(fh.fileno())
        self.entries.append(entry)

    def _upgrade(self) -> None:
        """Rewrite an older journal's header as this version's, whole or not at all."""
        header = {**self.header, 'version': VERSION}
        body = self.path.read_bytes().split(b'\n', 1)[1]
        _write_whole(self.path, _line(header) + body)
        self.header = header

    @property
    def answers(self) -> list[Entry]:
        """Return the plain session's answers that stand (``effective``)."""
        return effective(self.entries)

    @property
    def pairs(self) -> list[JournaledPair]:
        """Return the robot-given pairs and their commands (``pair_log``)."""
        return pair_log(self.entries)


def _write_whole(path: Path, data: bytes) -> None:
    """Write ``data`` as ``path`` through a fsynced temporary file and a rename."""
    tmp = path.with_name(path.name + '.tmp')
    with open(tmp, 'wb') as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def check_keys(answers: Sequence[Entry], keys: Sequence[str], path_of: np.ndarray,
               size: int) -> None:
    """
    Check journaled answers against Ω: bank indices in range and path keys equal.

    ``keys[k]`` is the path key of Ω's distinct path ``k``; raises ``JournalError`` naming the
    first answer that does not fit, so a journal from another planner/map is never replayed.
    """
    for e in answers:
        if not (0 <= e.i < size and 0 <= e.j < size):
            raise JournalError(f'answer to query {e.query_id} names bank weights ({e.i}, {e.j}) '
                               f'outside Ω of {size}')
        got = (keys[path_of[e.i]], keys[path_of[e.j]])
        if got != (e.key_a, e.key_b):
            raise JournalError(f'answer to query {e.query_id}: its paths are not the paths of '
                               'this Ω (another planner, map or scenario?)')


def identity(**fields: Optional[Any]) -> dict[str, Any]:
    """Return a JSON-ready identity mapping (numbers as plain Python types)."""
    out: dict[str, Any] = {}
    for k, v in fields.items():
        if isinstance(v, (np.integer,)):
            v = int(v)
        elif isinstance(v, (np.floating,)):
            v = float(v)
        out[k] = v
    return out


def entry_of(kind: str, a: 'Answer', bank: 'Bank', now: float, source: str) -> Entry:
    """Return the journal entry of an accepted answer (or of its undo) on ``bank``."""
    key = [path_key(bank.paths[bank.path_of[k]].features) for k in (a.i, a.j)]
    return Entry(kind, a.query_id, a.choice if kind in _ANSWERS else -1, a.i, a.j, key[0],
                 key[1], now, source)


def replay_into(session: 'Session', answers: Sequence[Entry], bank: 'Bank') -> int:
    """
    Replay journaled answers into a fresh session on Ω ``bank``; return how many.

    Every answer must fit Ω (``check_keys``) and be the query the session asks at that point,
    through the same ``Session.submit`` a live answer takes; else ``JournalError``.
    """
    check_keys(answers, [path_key(p.features) for p in bank.paths], bank.path_of, bank.size)
    for e in answers:
        q = session.current
        if q is None or (q.id, q.i, q.j) != (e.query_id, e.i, e.j):
            raise JournalError(f'journaled answer to query {e.query_id} does not replay: the '
                               f'learner now asks {q}')
        session.submit(e.query_id, e.choice)
    return len(answers)
