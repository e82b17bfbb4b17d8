"""
The durable session: an append-only journal of accepted answers (and undos), one record a line.

ROS-free. The learner writes each accepted answer here before it acknowledges it, so a learner
killed at any moment restarts with every acknowledged answer. The first line is a header naming
what the answers belong to (scenario, seed, run, |Ω|, p, method, form and a digest of Ω's
weights); a journal of another session set-up is refused with an error naming the differing
keys. The entries are in ``core.journal_entries``; the file itself (checksummed, chained
records written whole, one writer under a lock, the mark of what was acknowledged) in
``core.journal_file``.

Opening a journal accounts for every acknowledged record: all of them are read back, or the
open fails with ``JournalDamaged`` saying how many can be read and how many are lost (with
``repair``, it keeps the damaged file aside and goes on with the readable ones, and says so).
A torn last line, or a last line written but never acknowledged, is cut off and said.
Versions 1 and 2 (no checksums) are read as they are and rewritten as version 3, with a note.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
import hashlib
import json
import os
from pathlib import Path
import re
import time
from typing import Any, Mapping, Optional, Sequence, TYPE_CHECKING

import numpy as np
from pref_learning_ros.core.journal_entries import (ANSWER_KINDS, check_entry, effective, Entry,
                                                    JournaledPair, KINDS, misplaced, PAIR_KINDS,
                                                    pair_log, PairEntry, VERSION)
from pref_learning_ros.core.journal_file import (Appender, fsync_dir, JournalBusy,
                                                 JournalDamaged, JournalError, Mark, record,
                                                 Scan, scan, write_whole)

if TYPE_CHECKING:                      # annotations only: the journal needs no learner
    from pref_learning_ros.core.bank import Bank
    from pref_learning_ros.core.learning import Answer
    from pref_learning_ros.core.session import Session

__all__ = ['ENV_FOLDER', 'Entry', 'FORMAT', 'Journal', 'JournalBusy', 'JournalDamaged',
           'JournaledPair', 'JournalError', 'KINDS', 'PAIR_KINDS', 'PairEntry', 'READS',
           'Recovery', 'SessionNameError', 'VERSION', 'bank_key', 'check_keys',
           'default_folder', 'digest', 'effective', 'entry_of', 'identity', 'journal_path',
           'mark_path', 'mismatch', 'pair_log', 'path_key', 'replay_into']

FORMAT = 'pref_learning_ros.journal'
READS = (1, 2, 3)          # 1: the plain session; 2: robot-given pairs; 3: checksummed, chained
ENV_FOLDER = 'PREF_LEARNING_STATE'
_SESSION_NAME = re.compile(r'^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$')


class SessionNameError(JournalError):
    """A session name that is not 1-64 of letters, digits, ``_ . -`` (a parameter error)."""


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
        raise SessionNameError(f'session name must be 1-64 of letters, digits, _ . - (not '
                               f'starting with . _ or -), got {session!r}')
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


def mismatch(header: Mapping[str, Any], want: Mapping[str, Any]) -> list[str]:
    """Return the identity keys whose values differ between a journal header and ``want``."""
    return sorted(k for k in want if header.get(k) != want[k])


@dataclass
class Recovery:
    """What opening a journal found and did: records kept and lost, tails cut, upgrades."""

    kept: int = 0                  # records (answers, undos, pairs) read back and kept
    lost: Optional[int] = 0        # acknowledged records that could not be read (None: unknown)
    unacked: int = 0               # whole records written but never acknowledged: dropped
    torn: bool = False             # a torn last line (never acknowledged) was cut off
    upgraded: Optional[int] = None  # the version of an old journal rewritten as this one
    damaged_copy: Optional[Path] = None   # where a repaired journal's damaged file was kept

    def text(self) -> str:
        """Return what a resume says about the file, e.g. ``0 lost; a torn last line ...``."""
        out = ['an unknown number lost' if self.lost is None else f'{self.lost} lost']
        if self.damaged_copy is not None:
            out.append(f'the damaged journal is kept as {self.damaged_copy}')
        if self.torn:
            out.append('a torn last line (never acknowledged) was dropped')
        if self.unacked:
            out.append(f'{self.unacked} line(s) written but never acknowledged were dropped')
        if self.upgraded is not None:
            out.append(f'a version-{self.upgraded} journal without checksums was read as it '
                       f'is and rewritten as version {VERSION}')
        return '; '.join(out)


class Journal:
    """An open journal file, locked for this writer; ``Journal.open`` creates or reads it."""

    def __init__(self, path: Path, header: dict[str, Any], entries: list[Entry | PairEntry],
                 appender: Appender, recovery: Recovery) -> None:
        self.path = path
        self.header = header
        self.entries = entries
        self.recovery = recovery
        self._app = appender

    @property
    def torn(self) -> bool:
        """Return whether a torn last line was found (and cut off)."""
        return self.recovery.torn

    @classmethod
    def open(cls, path: os.PathLike | str, identity: Mapping[str, Any],  # noqa: A003
             repair: bool = False) -> 'Journal':
        """
        Open ``path`` for ``identity`` (JSON-ready mapping) as its one writer: resume or start.

        Raises ``JournalBusy`` when another writer holds it, ``JournalDamaged`` when
        acknowledged records cannot be read back (unless ``repair``: then the damaged file is
        kept aside and the readable records go on), ``JournalError`` for a foreign file or one
        of another session set-up; the file is untouched then.
        """
        path = Path(path)
        want = {k: identity[k] for k in sorted(identity)}
        path.parent.mkdir(parents=True, exist_ok=True)
        mark = Mark(mark_path(path))
        try:
            if not path.exists():
                return cls._start(path, want, mark, repair)
            return cls._resume(path, want, mark, repair)
        except BaseException:
            mark.close()
            raise

    @classmethod
    def _start(cls, path: Path, want: dict, mark: Mark, repair: bool) -> 'Journal':
        held, lost = mark.read(), 0
        if held and held['records'] > 0:
            lost = held['records']
            if not repair:
                raise JournalDamaged(f'{path} is missing but {lost} of its records were '
                                     f'acknowledged ({mark.path}): the session is lost; set '
                                     'journal_repair to start it afresh, or remove the .ack '
                                     'file too', 0, lost)
        header = {'format': FORMAT, 'version': VERSION, **want}
        line, chain = record(header, '')
        write_whole(path, line)             # the header appears whole or not at all
        mark.write(0, chain)
        fsync_dir(path.parent)
        return cls(path, header, [], Appender(path, len(line), chain, 0, mark),
                   Recovery(lost=lost))

    @classmethod
    def _resume(cls, path: Path, want: dict, mark: Mark, repair: bool) -> 'Journal':
        raw = path.read_bytes()
        version = _version(raw, path)
        sc = scan(raw, version >= 3)
        if not sc.docs:
            raise JournalDamaged(f'{path}: {sc.problem or "the header is torn"} (the header)',
                                 0, None)
        header = sc.docs[0]
        bad = mismatch(header, want)
        if bad:
            shown = ', '.join(f'{k}: journal {header.get(k)!r} vs now {want[k]!r}' for k in bad)
            raise JournalError(f'{path} belongs to another session set-up ({shown}); use '
                               'another session name or remove the file')
        rec, keep = _account(path, raw, sc, mark, repair)
        entries = _entries(path, sc.docs[1:keep + 1], version)
        if rec.damaged_copy is not None or version < 3:        # rewrite whole, checked
            header = {**header, 'version': VERSION}
            data, chain = b'', ''
            for doc in [header] + sc.docs[1:keep + 1]:
                line, chain = record(doc, chain)
                data += line
            write_whole(path, data)
            good = len(data)
        else:
            good, chain = sc.ends[keep], sc.chains[keep]
            if good != len(raw):                      # a torn or unacknowledged tail: cut it
                os.truncate(path, good)
                _fsync(path)
        mark.write(keep, chain)
        return cls(path, header, entries, Appender(path, good, chain, keep, mark), rec)

    def append(self, entry: Entry | PairEntry) -> None:
        """Write one entry durably (whole, fsync, ack mark) before the caller acknowledges it."""
        check_entry(asdict(entry), 'new entry')      # never write what cannot be read back
        problem = misplaced(sum(e.kind == 'pair' for e in self.entries), entry)
        if problem:
            raise JournalError(f'new entry: {problem}')
        self._app.append(asdict(entry))
        self.entries.append(entry)

    def close(self) -> None:
        """Close the file and release the session's lock (a dead process releases it too)."""
        self._app.close()
        self._app.mark.close()

    def archive(self) -> Path:
        """Close and move this journal (and its mark) aside as ``<name>.<UTC time>.journal``."""
        self.close()
        stamp = time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())
        to = self.path.with_name(f'{self.path.stem}.{stamp}{self.path.suffix}')
        os.replace(mark_path(self.path), mark_path(to))
        os.replace(self.path, to)
        fsync_dir(self.path.parent)
        return to

    @property
    def answers(self) -> list[Entry]:
        """Return the plain session's answers that stand (``effective``)."""
        return effective(self.entries)

    @property
    def pairs(self) -> list[JournaledPair]:
        """Return the robot-given pairs and their commands (``pair_log``)."""
        return pair_log(self.entries)


def mark_path(path: Path) -> Path:
    """Return the ack mark (and lock) file of journal ``path``: ``<name>.journal.ack``."""
    return path.with_name(path.name + '.ack')


def _version(raw: bytes, path: Path) -> int:
    """Return the version a journal's first line names; ``JournalError`` if it is none."""
    try:
        header = json.loads(raw.split(b'\n', 1)[0])
    except (ValueError, UnicodeDecodeError):
        header = None
    if not isinstance(header, dict) or header.get('format') != FORMAT:
        raise JournalError(f'{path} is not a {FORMAT} file (foreign or corrupt header)')
    version = header.get('version')
    if version not in READS:
        raise JournalError(f'{path}: journal version {version!r}, this code reads versions '
                           f'{", ".join(map(str, READS))}')
    return version


def _account(path: Path, raw: bytes, sc: Scan, mark: Mark,
             repair: bool) -> tuple['Recovery', int]:
    """
    Compare what was read with what was acknowledged; return the recovery and records to keep.

    Raises ``JournalDamaged`` for any acknowledged record not read back (unless ``repair``).
    """
    n = len(sc.docs) - 1
    rec = Recovery(torn=sc.torn and not sc.problem)
    if not sc.checked:                        # versions 1, 2: every whole line was acknowledged
        held, why = {'records': n}, sc.problem
        rec.upgraded = sc.docs[0].get('version')
    else:
        held, why = mark.read(), sc.problem
    acked = held['records'] if held else None
    if not why and n and acked is None:
        why = (f'its ack mark {mark.path} is missing or unreadable, so whether acknowledged '
               'lines are missing cannot be told')
    elif not why and acked is not None and acked > n:
        why = (f'it holds {n} whole record(s) but {acked} were acknowledged: the last '
               f'{acked - n} were cut off or deleted')
    elif not why and sc.checked and acked is not None and sc.chains[acked] != held['chain']:
        why, acked = 'its records are not the ones acknowledged (lines were changed)', None
    keep = n if acked is None else min(acked, n)
    rec.kept = keep
    if not why:
        rec.unacked = n - keep
        return rec, keep
    rec.lost = None if acked is None else acked - keep
    lost = 'an unknown number' if rec.lost is None else rec.lost
    text = f'{path}: {why}; {keep} acknowledged record(s) can be read back, {lost} lost'
    if not repair:
        raise JournalDamaged(f'{text}; to go on with the readable ones set journal_repair:=true '
                             '(the damaged file is kept aside)', keep, rec.lost)
    stamp = time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())
    rec.damaged_copy = path.with_name(f'{path.name}.damaged-{stamp}')
    write_whole(rec.damaged_copy, raw)
    return rec, keep


def _entries(path: Path, docs: Sequence[dict], version: int) -> list[Entry | PairEntry]:
    """Return the journal entries of verified records (line 2 on); ``JournalError`` if bad."""
    out: list[Entry | PairEntry] = []
    pairs = 0
    for n, doc in enumerate(docs, start=2):
        e = check_entry(doc, f'{path}: line {n}', version)
        problem = misplaced(pairs, e)
        if problem:
            raise JournalError(f'{path}: line {n}: {problem} (corrupt journal)')
        pairs += e.kind == 'pair'
        out.append(e)
    return out


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDWR)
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
    return Entry(kind, a.query_id, a.choice if kind in ANSWER_KINDS else -1, a.i, a.j, key[0],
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
