"""A journal under faults: disk full, a second writer, and each kind of damage is found."""

import errno
import json
import os
import subprocess
import sys

from journal_helpers import write_journal
from pref_learning_ros.core import journal_file
from pref_learning_ros.core.journal import (Entry, Journal, journal_path, JournalBusy,
                                            JournalDamaged, JournalError, mark_path)
import pytest

ID = {'scenario': 'mobile-s', 'seed': 0, 'run': 0, 'method': 'regret'}
CHOICES = (1, 0, 1, 1, 0, 0)                     # 'BABBAA': the six acknowledged answers


def _answer(k, choice):
    return Entry('answer', k, choice, i=k, j=k + 1, key_a=f'a{k}', key_b=f'b{k}', time=1.0 + k)


@pytest.fixture
def six(tmp_path):
    """Return a closed journal holding six acknowledged answers."""
    path = journal_path(tmp_path, 's')
    j = Journal.open(path, ID)
    for k, c in enumerate(CHOICES, start=1):
        j.append(_answer(k, c))
    j.close()
    return path


def _damaged(path, lines):
    path.write_bytes(b'\n'.join(lines))
    before = path.read_bytes()
    with pytest.raises(JournalDamaged) as exc:
        Journal.open(path, ID)
    assert path.read_bytes() == before                   # refused: nothing touched
    return exc.value


def test_flipping_the_last_answers_choice_is_found_not_resumed_as_another_answer(six):
    lines = six.read_bytes().split(b'\n')
    assert b'"choice":0' in lines[6]
    lines[6] = lines[6].replace(b'"choice":0', b'"choice":1')       # BABBAA -> BABBAB
    exc = _damaged(six, lines)
    assert 'line 7 is damaged' in str(exc) and (exc.readable, exc.lost) == (5, 1)
    assert '1 lost' in str(exc) and '0 lost' not in str(exc)


def test_cutting_the_file_in_the_middle_of_line_3_counts_the_lost_answers(six):
    raw = six.read_bytes()
    cut = raw.index(b'\n', raw.index(b'\n') + 1) + 1 + 20            # 20 bytes into line 3
    six.write_bytes(raw[:cut])
    with pytest.raises(JournalDamaged) as exc:
        Journal.open(six, ID)
    assert (exc.value.readable, exc.value.lost) == (1, 5)
    assert '6 were acknowledged' in str(exc.value) and '5 lost' in str(exc.value)


@pytest.mark.parametrize('kind', ['reordered', 'deleted', 'deleted last', 'garbage', 'flip'])
def test_each_kind_of_damage_is_found_and_says_how_many_are_lost(six, kind):
    lines = six.read_bytes().split(b'\n')          # header, six records, b''
    if kind == 'reordered':
        lines[3], lines[4] = lines[4], lines[3]
        want = ('line 4 does not follow line 3', 2, 4)
    elif kind == 'deleted':
        del lines[2]
        want = ('line 3 does not follow line 2', 1, 5)
    elif kind == 'deleted last':
        del lines[6]
        want = ('the last 1 were cut off or deleted', 5, 1)
    elif kind == 'garbage':
        lines.insert(3, b'\x00\xffnot json')
        want = ('line 4 is not a JSON record', 2, 4)
    else:
        lines[2] = lines[2].replace(b'"i":2', b'"i":3')            # one bit in an index
        want = ('line 3 is damaged', 1, 5)
    exc = _damaged(six, lines)
    assert want[0] in str(exc) and (exc.readable, exc.lost) == want[1:]


def test_a_damaged_header_or_a_deleted_journal_or_ack_mark_is_found(six):
    raw = six.read_bytes()
    six.write_bytes(raw.replace(b'"seed":0', b'"seed":1', 1))
    with pytest.raises(JournalDamaged, match='line 1 is damaged'):
        Journal.open(six, ID)
    six.write_bytes(raw)
    mark = mark_path(six).read_bytes()
    mark_path(six).unlink()
    with pytest.raises(JournalDamaged, match='ack mark .* is missing or unreadable'):
        Journal.open(six, ID)
    mark_path(six).write_bytes(mark)
    six.unlink()
    with pytest.raises(JournalDamaged, match='is missing but 6 of its records were acknowledged'):
        Journal.open(six, ID)


def test_repair_keeps_the_damaged_file_and_goes_on_with_the_readable_answers(six):
    lines = six.read_bytes().split(b'\n')
    damaged = b'\n'.join(lines[:4] + lines[5:])                    # line 5 deleted
    six.write_bytes(damaged)
    j = Journal.open(six, ID, repair=True)
    assert [e.query_id for e in j.answers] == [1, 2, 3] and j.recovery.lost == 3
    assert j.recovery.text().startswith('3 lost; the damaged journal is kept as ')
    assert j.recovery.damaged_copy.read_bytes() == damaged
    j.append(_answer(4, 1))
    j.close()
    again = Journal.open(six, ID)                                   # whole and checked again
    assert [(e.query_id, e.choice) for e in again.answers] == [(1, 1), (2, 0), (3, 1), (4, 1)]
    assert again.recovery.text() == '0 lost'
    again.close()


def test_a_line_written_but_never_acknowledged_is_dropped_and_said(tmp_path):
    path = journal_path(tmp_path, 's')
    write_journal(path, [json.loads(json.dumps(_answer(k, 0).__dict__)) for k in (1, 2)], ID,
                  acked=1)                  # killed between the record's fsync and its mark
    j = Journal.open(path, ID)
    assert [e.query_id for e in j.answers] == [1] and j.recovery.unacked == 1
    assert 'written but never acknowledged were dropped' in j.recovery.text()
    assert len(path.read_text().splitlines()) == 2
    j.close()


def test_a_second_writer_is_refused_with_the_holders_pid_until_the_first_closes(tmp_path):
    path = journal_path(tmp_path, 's')
    first = Journal.open(path, ID)
    first.append(_answer(1, 0))
    with pytest.raises(JournalBusy, match=f'in use by another learner \\(pid {os.getpid()}\\)'):
        Journal.open(path, ID)
    first.append(_answer(2, 1))                       # the first writer is not disturbed
    first.close()
    again = Journal.open(path, ID)
    assert [e.query_id for e in again.answers] == [1, 2]
    again.close()


def test_a_second_writer_in_another_process_is_refused(tmp_path):
    path = journal_path(tmp_path, 's')
    first = Journal.open(path, ID)
    code = ('import sys; from pref_learning_ros.core.journal import Journal, JournalBusy\n'
            'try:\n    Journal.open(sys.argv[1], {"scenario": "mobile-s", "seed": 0, "run": 0,'
            ' "method": "regret"})\nexcept JournalBusy as e:\n    print(e); sys.exit(9)\n')
    out = subprocess.run([sys.executable, '-c', code, str(path)], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 9 and f'pid {os.getpid()}' in out.stdout
    first.close()
    out = subprocess.run([sys.executable, '-c', code, str(path)], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr


class _Full:
    """os.pwrite that writes ``room`` bytes of a record and then fails with ENOSPC."""

    def __init__(self, room):
        self.room, self.real = room, os.pwrite

    def __call__(self, fd, data, offset):
        if len(data) <= journal_file.MARK_SIZE and offset == 0:
            return self.real(fd, data, offset)          # the ack mark: a block in place
        if self.room <= 0:
            raise OSError(errno.ENOSPC, 'No space left on device')
        n = self.real(fd, data[:self.room], offset)
        self.room -= n
        return n


def test_disk_full_leaves_no_torn_line_and_every_acknowledged_answer_survives(
        tmp_path, monkeypatch):
    path = journal_path(tmp_path, 's')
    j = Journal.open(path, ID)
    for k in range(1, 22):
        j.append(_answer(k, k % 2))
    size = path.stat().st_size
    monkeypatch.setattr(journal_file.os, 'pwrite', _Full(40))   # answer 22: 40 bytes, then full
    with pytest.raises(OSError, match='No space left'):
        j.append(_answer(22, 0))
    assert path.stat().st_size == size and len(j.answers) == 21   # the fragment is cut off
    monkeypatch.undo()                                             # space returns
    j.append(_answer(22, 1))
    j.append(_answer(23, 0))
    j.close()
    again = Journal.open(path, ID)
    assert [e.query_id for e in again.answers] == list(range(1, 24))
    assert again.recovery.text() == '0 lost'
    again.close()


def test_a_fragment_that_could_not_be_cut_is_cut_before_the_next_append(
        tmp_path, monkeypatch):
    path = journal_path(tmp_path, 's')
    j = Journal.open(path, ID)
    j.append(_answer(1, 0))
    size = path.stat().st_size
    monkeypatch.setattr(journal_file.os, 'pwrite', _Full(30))
    monkeypatch.setattr(journal_file.os, 'ftruncate', _no_truncate)
    with pytest.raises(OSError):
        j.append(_answer(2, 0))
    assert path.stat().st_size == size + 30                        # the torn fragment stayed
    monkeypatch.undo()
    j.append(_answer(2, 1))
    j.close()
    again = Journal.open(path, ID)
    assert [(e.query_id, e.choice) for e in again.answers] == [(1, 0), (2, 1)]
    again.close()


def _no_truncate(fd, size):
    raise OSError(errno.EIO, 'truncate failed')


def test_disk_full_on_a_real_small_filesystem(tmp_path):
    """A 64 KiB tmpfs (root only): fill it, the append fails whole, free it, go on."""
    mnt = tmp_path / 'small'
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=64k', 'tmpfs',
                                            str(mnt)], capture_output=True).returncode != 0:
        pytest.skip('cannot mount a tmpfs here (needs root)')
    try:
        path = journal_path(mnt, 's')
        j = Journal.open(path, ID)
        filler = mnt / 'filler'
        with open(filler, 'wb', buffering=0) as fh:
            try:
                while True:
                    fh.write(b'x' * 256)
            except OSError:
                pass
        k, failed = 0, None
        while failed is None and k < 1000:
            k += 1
            try:
                j.append(_answer(k, 0))
            except OSError as exc:
                failed = exc
        assert failed is not None and failed.errno == errno.ENOSPC
        filler.unlink()
        j.append(_answer(k, 1))
        j.close()
        again = Journal.open(path, ID)
        assert [e.query_id for e in again.answers] == list(range(1, k + 1))
        again.close()
    finally:
        subprocess.run(['umount', str(mnt)], capture_output=True)


def test_a_bad_journal_is_a_journal_error_and_a_session_name_a_parameter_error(tmp_path):
    from pref_learning_ros.nodes.guard import exit_code_of, EXIT_CODES
    with pytest.raises(JournalError) as bad_name:
        journal_path(tmp_path, '../x')
    assert exit_code_of(bad_name.value) == EXIT_CODES['parameter'] == 3
    assert exit_code_of(JournalDamaged('x', 1, 2)) == EXIT_CODES['journal'] == 9
    assert exit_code_of(JournalBusy('x')) == 9
