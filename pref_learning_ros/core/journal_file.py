"""
The journal's file on disk: whole checksummed records in a chain, one writer, an ack mark.

ROS-free; ``core.journal`` builds the session journal on it (docs/reliability.md).

* **Records.** Every line is one JSON object carrying ``crc`` (a digest of the record itself)
  and ``chain`` (a digest of the previous line's ``chain`` and this ``crc``; the header's chain
  is its crc). A changed byte breaks the line's ``crc``; a deleted, moved or inserted line
  breaks the next line's ``chain``. Journals of versions 1 and 2 have neither (``checked``
  False): they are read as they are and rewritten in this format (docs/reliability.md).
* **Whole records.** A record is written at the end of the good part (``pwrite``), fsynced,
  and only then counted. A failed write is cut off at once; if even that fails, the tail is
  cut before the next append, so a torn write never poisons the records after it.
* **One writer.** ``<journal>.ack`` is locked (``flock``, released when the process dies) by the
  learner that writes the journal; a second one on the same session is refused with the
  holder's pid.
* **The ack mark.** The same file holds how many records were acknowledged and the chain of
  the last one, rewritten (one fixed-size block, fsynced) after each record and before the
  learner acknowledges it. A journal cut short, or with its last lines deleted, has fewer
  records than its mark: the loss is counted, never hidden as a torn last line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import errno
import fcntl
import hashlib
import json
import os
from pathlib import Path
from typing import Any, Mapping, Optional

MARK_SIZE = 256                        # bytes of the ack mark: one block, rewritten in place


class JournalError(ValueError):
    """A journal that cannot be used: foreign, corrupt, or of another session set-up."""


class JournalBusy(JournalError):
    """Another learner holds the session: one writer per journal."""


class JournalDamaged(JournalError):
    """Acknowledged records that cannot be read back: damaged, cut or deleted lines."""

    def __init__(self, message: str, readable: int, lost: Optional[int]) -> None:
        super().__init__(message)
        self.readable = readable       # records before the first damage (header excluded)
        self.lost = lost               # acknowledged records after it (None: unknown)


def _canonical(doc: Mapping[str, Any]) -> str:
    return json.dumps({k: v for k, v in doc.items() if k not in ('crc', 'chain')},
                      sort_keys=True, separators=(',', ':'))


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def record(doc: Mapping[str, Any], prev: str) -> tuple[bytes, str]:
    """Return the line of ``doc`` after chain ``prev`` ('' for the header) and its chain."""
    crc = _digest(_canonical(doc))
    chain = _digest(prev + crc) if prev else crc
    line = json.dumps({**doc, 'crc': crc, 'chain': chain}, sort_keys=True,
                      separators=(',', ':'))
    return (line + '\n').encode(), chain


def plain_line(doc: Mapping[str, Any]) -> bytes:
    """Return ``doc`` as an unchecked line (versions 1 and 2, for tests of old journals)."""
    return (json.dumps(doc, sort_keys=True, separators=(',', ':')) + '\n').encode()


@dataclass
class Scan:
    """What reading a journal found: the verified records, where the damage starts, its tail."""

    docs: list[dict] = field(default_factory=list)   # verified lines, header first
    chains: list[str] = field(default_factory=list)  # chain after each verified line
    ends: list[int] = field(default_factory=list)    # byte offset after each verified line
    torn: bool = False             # the file ends in a line without its newline
    problem: str = ''              # why line ``bad_line`` cannot be used ('' : none)
    bad_line: int = 0
    checked: bool = True           # the records carry crc and chain (version 3 on)


def scan(raw: bytes, checked: bool) -> Scan:
    """Read every line of ``raw``; stop at the first one that fails its checksum or chain."""
    out, pos, prev = Scan(checked=checked), 0, ''
    lines = raw.split(b'\n')
    out.torn = bool(lines.pop())
    for n, text in enumerate(lines, start=1):
        try:
            doc = json.loads(text)
            if not isinstance(doc, dict):
                raise ValueError('not an object')
        except (ValueError, UnicodeDecodeError):
            out.problem, out.bad_line = f'line {n} is not a JSON record', n
            return out
        if checked:
            crc = _digest(_canonical(doc))
            if doc.get('crc') != crc:
                out.problem, out.bad_line = f'line {n} is damaged (its checksum differs)', n
                return out
            if doc.get('chain') != (_digest(prev + crc) if prev else crc):
                out.problem, out.bad_line = (f'line {n} does not follow line {n - 1} (a line '
                                             'was deleted, moved or inserted)'), n
                return out
            prev = doc['chain']
        pos += len(text) + 1
        out.docs.append({k: v for k, v in doc.items() if k not in ('crc', 'chain')})
        out.chains.append(prev)
        out.ends.append(pos)
    return out


class Mark:
    """The locked ``<journal>.ack`` file: one writer, and the acknowledged record count."""

    def __init__(self, path: Path) -> None:
        self.path = path
        # a file object, not a bare fd: a writer dropped without close() still releases it
        self._fh = os.fdopen(os.open(path, os.O_RDWR | os.O_CREAT, 0o644), 'r+b', buffering=0)
        self.fd = self._fh.fileno()
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            held = self.read()
            self.close()
            if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise
            pid = f' (pid {held["pid"]})' if held and 'pid' in held else ''
            raise JournalBusy(f'session journal {path.with_suffix("")} is in use by another '
                              f'learner{pid}: one learner per session; stop it or choose '
                              'another session name') from None

    def read(self) -> Optional[dict]:
        """Return the mark ({records, chain, pid}), or None when empty or unreadable."""
        try:
            doc = json.loads(os.pread(self.fd, MARK_SIZE, 0).decode().strip() or 'null')
        except (ValueError, UnicodeDecodeError):
            return None
        if not isinstance(doc, dict) or doc.get('crc') != _digest(_canonical(doc)):
            return None
        return doc if isinstance(doc.get('records'), int) else None

    def write(self, records: int, chain: str) -> None:
        """Rewrite the mark in place (one block) and fsync it."""
        doc = {'records': records, 'chain': chain, 'pid': os.getpid()}
        text = json.dumps({**doc, 'crc': _digest(_canonical(doc))}, sort_keys=True)
        data = text.encode().ljust(MARK_SIZE - 1) + b'\n'
        if os.pwrite(self.fd, data, 0) != len(data):
            raise OSError(errno.EIO, 'short write of the journal ack mark')
        os.fsync(self.fd)

    def close(self) -> None:
        """Close the file: the lock is released."""
        self._fh.close()


class Appender:
    """Append whole records at the end of the journal's good part; cut what a failure left."""

    def __init__(self, path: Path, good: int, chain: str, records: int, mark: Mark) -> None:
        self._fh = open(path, 'r+b', buffering=0)
        self.fd = self._fh.fileno()
        self.good, self.chain, self.records, self.mark = good, chain, records, mark

    def append(self, doc: Mapping[str, Any]) -> None:
        """Write ``doc`` (fsync), then the mark; on any failure cut the record off and raise."""
        line, chain = record(doc, self.chain)
        if os.fstat(self.fd).st_size != self.good:      # a failed write left a tail: cut it
            os.ftruncate(self.fd, self.good)
            os.fsync(self.fd)
        try:
            done = 0
            while done < len(line):
                done += os.pwrite(self.fd, line[done:], self.good + done)
            os.fsync(self.fd)
            self.mark.write(self.records + 1, chain)
        except OSError:
            try:
                os.ftruncate(self.fd, self.good)
                os.fsync(self.fd)
            except OSError:
                pass                   # cut before the next append (size check above)
            raise
        self.good += len(line)
        self.chain, self.records = chain, self.records + 1

    def close(self) -> None:
        """Close the file (the mark is closed by its owner)."""
        self._fh.close()


def write_whole(path: Path, data: bytes) -> None:
    """Write ``data`` as ``path`` through a fsynced temporary file, a rename and a folder fsync."""
    tmp = path.with_name(path.name + '.tmp')
    with open(tmp, 'wb') as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    fsync_dir(path.parent)


def fsync_dir(folder: Path) -> None:
    """Fsync a folder, so a file created or renamed in it survives a crash."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
