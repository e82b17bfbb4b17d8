"""The durable-session journal: durable appends, torn lines, foreign files, other set-ups, undo."""

import json
import os

from journal_helpers import write_journal
import numpy as np
from pref_learning_ros.core.journal import (check_keys, default_folder, effective, Entry, Journal,
                                            journal_path, JournalDamaged, JournalError,
                                            mark_path, PairEntry, path_key, VERSION)
from pref_learning_ros.core.learning import Learner
from pref_learning_ros.core.session import AnswerRejected, Session
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import build_bank, run_streams
import pytest

ID = {'scenario': 'mobile-s', 'seed': 0, 'run': 0, 'bank_size': 200, 'p': 0.85,
      'method': 'regret', 'form': 'excess', 'weights': 'abc123'}


def _answer(k, choice=0):
    return Entry('answer', k, choice, i=k, j=k + 1, key_a=f'a{k}', key_b=f'b{k}', time=1.0 + k,
                 source='test')


def test_new_journal_writes_a_header_and_reads_back_every_entry(tmp_path):
    path = journal_path(tmp_path / 'deep' / 'folder', 'run-1')
    j = Journal.open(path, ID)
    assert j.entries == [] and not j.torn
    for k in (1, 2, 3):
        j.append(_answer(k, k % 2))
    j.append(Entry('undo', 3, time=9.0))
    j.close()
    again = Journal.open(path, ID)
    assert again.entries == j.entries and not again.torn
    assert [e.query_id for e in again.answers] == [1, 2]
    header = json.loads(path.read_text().splitlines()[0])
    assert header['format'] == 'pref_learning_ros.journal' and header['seed'] == 0


def test_a_torn_last_line_is_ignored_and_cut_before_the_next_append(tmp_path):
    path = journal_path(tmp_path, 's')
    j = Journal.open(path, ID)
    j.append(_answer(1))
    ack_after_first = mark_path(path).read_bytes()
    j.append(_answer(2))
    j.close()
    whole = path.read_bytes()
    path.write_bytes(whole[:-7])        # a kill in the middle of a write: before its ack mark
    mark_path(path).write_bytes(ack_after_first)
    torn = Journal.open(path, ID)
    assert torn.torn and [e.query_id for e in torn.entries] == [1]
    torn.append(_answer(2, 1))
    torn.close()
    again = Journal.open(path, ID)
    assert not again.torn and [(e.query_id, e.choice) for e in again.entries] == [(1, 0), (2, 1)]


@pytest.mark.parametrize('content', [b'', b'hello\n', b'{"format": "other"}\n',
                                     b'\x89PNG\r\n\x1a\n\x00\x00', b'[1, 2]\n'])
def test_a_foreign_file_is_refused_and_left_alone(tmp_path, content):
    path = journal_path(tmp_path, 's')
    path.write_bytes(content)
    with pytest.raises(JournalError, match='not a pref_learning_ros.journal file'):
        Journal.open(path, ID)
    assert path.read_bytes() == content


def test_a_corrupt_line_in_the_middle_is_an_error_not_a_silent_skip(tmp_path):
    path = journal_path(tmp_path, 's')
    j = Journal.open(path, ID)
    j.append(_answer(1))
    j.append(_answer(2))
    j.close()
    lines = path.read_bytes().split(b'\n')
    lines[1] = b'{"kind": "answer", "query_id": "x"'
    path.write_bytes(b'\n'.join(lines))
    before = path.read_bytes()
    with pytest.raises(JournalDamaged, match='line 2'):
        Journal.open(path, ID)
    write_journal(path, [{'kind': 'answer', 'query_id': 1, 'choice': 7}])   # checksums fine
    with pytest.raises(JournalError, match='bad journal entry'):
        Journal.open(path, ID)
    path.write_bytes(before)
    with pytest.raises(JournalError):
        Journal.open(path, ID)
    assert path.read_bytes() == before


def test_a_journal_of_another_scenario_or_bank_is_refused_naming_the_keys(tmp_path):
    path = journal_path(tmp_path, 's')
    Journal.open(path, ID).append(_answer(1))
    before = path.read_bytes()
    for change in ({'scenario': 'driver'}, {'weights': 'fff'}, {'seed': 1, 'run': 4}):
        with pytest.raises(JournalError, match='another session set-up') as exc:
            Journal.open(path, {**ID, **change})
        for key in change:
            assert key in str(exc.value)
    assert path.read_bytes() == before


@pytest.mark.parametrize('name', ['', '../x', 'a/b', '.hidden', 'x' * 65, 'a b', None])
def test_bad_session_names_are_refused(tmp_path, name):
    with pytest.raises(JournalError, match='session name'):
        journal_path(tmp_path, name)


def test_default_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv('PREF_LEARNING_STATE', str(tmp_path))
    assert default_folder() == tmp_path
    monkeypatch.delenv('PREF_LEARNING_STATE')
    monkeypatch.setenv('XDG_STATE_HOME', str(tmp_path / 'x'))
    assert default_folder() == tmp_path / 'x' / 'pref_learning_ros'
    monkeypatch.delenv('XDG_STATE_HOME')
    assert str(default_folder()).endswith(os.path.join('.local', 'state', 'pref_learning_ros'))


def test_undo_entries_take_back_answers_in_order():
    es = [_answer(1), _answer(2), Entry('undo', 2), _answer(2, 1), Entry('undo', 2),
          Entry('undo', 1), Entry('undo', 1), _answer(1, 1)]
    assert [(e.query_id, e.choice) for e in effective(es)] == [(1, 1)]


@pytest.fixture(scope='module')
def bank():
    scen = load_scenario('mobile-s')
    return build_bank(scen, 0, scen.weight_space.sample(run_streams(0, 0).bank, 200))


def test_path_keys_catch_a_journal_from_another_bank(bank):
    keys = [path_key(p.features) for p in bank.paths]
    po = bank.path_of
    good = Entry('answer', 1, 0, 3, 9, keys[po[3]], keys[po[9]])
    check_keys([good], keys, po, bank.size)
    with pytest.raises(JournalError, match='not the paths of this'):
        check_keys([Entry('answer', 1, 0, 3, 9, keys[po[3]], 'x')], keys, po, bank.size)
    with pytest.raises(JournalError, match='outside'):
        check_keys([Entry('answer', 1, 0, 3, 900, 'a', 'b')], keys, po, bank.size)


def test_session_undo_is_a_replay_of_all_but_the_last_answer(bank):
    seed = run_streams(0, 0).selector_seed
    s = Session(Learner(bank, p=0.85, seed=seed), max_iterations=4)
    with pytest.raises(AnswerRejected, match='no answer to undo'):
        s.undo()
    for c in (0, 1, 1):
        s.submit(None, c)
    q3 = s.learner.history[-1]
    undone = s.undo()
    assert undone == q3 and s.iteration == 2 and s.current.id == 3
    ref = Session.replay(Learner(bank, p=0.85, seed=seed), [(1, 0), (2, 1)], max_iterations=4)
    assert s.current == ref.current
    np.testing.assert_array_equal(s.learner.log_posterior, ref.learner.log_posterior)
    s.submit(3, 0)                                 # the reopened query takes a new answer
    s.submit(None, 0)
    assert s.done and s.undo().query_id == 4 and not s.done and s.current.id == 4


# -- robot-given start-goal pairs (version 2) ------------------------------------------------
def _pair(n, goal=(1.6, 0.8)):
    return PairEntry('pair', n, (-0.7, 0.8, 0.0), goal, bank_key=f'bank{n}', map_key='map0',
                     time=5.0 + n, source='goal pose')


def _on_pair(kind, k, choice=0):
    return Entry(kind, k, choice if kind == 'pair_answer' else -1, k, k + 2, f'a{k}', f'b{k}',
                 time=6.0 + k, source='/query/answer seq 9')


def _mixed():
    """Return a session: two plain answers, an undo, then two pairs with answers and an undo."""
    return [_answer(1), _answer(2, 1), Entry('undo', 2), _pair(1), _on_pair('pair_answer', 2),
            _on_pair('pair_answer', 3, 2), _on_pair('pair_undo', 3), _pair(2, (0.3, 2.3)),
            _on_pair('pair_answer', 3, 1)]


def _v1_journal(path):
    """Write a version-1 journal (as the previous release wrote it): two plain lines."""
    head = {'format': 'pref_learning_ros.journal', 'version': 1, **ID}
    lines = [head] + [dict(_answer(1).__dict__), dict(Entry('undo', 1).__dict__)]
    path.write_text(''.join(json.dumps(d, sort_keys=True) + '\n' for d in lines))


def test_pair_entries_round_trip_with_their_lines_and_leave_the_plain_answers(tmp_path):
    path = journal_path(tmp_path, 'pairs')
    j = Journal.open(path, ID)
    for e in _mixed():
        j.append(e)
    j.close()
    again = Journal.open(path, ID)
    assert again.entries == j.entries and again.header['version'] == VERSION == 3
    assert [e.query_id for e in again.answers] == [1]            # pair lines are not plain
    pairs = again.pairs
    assert [(p.entry.pair, p.line, p.entry.goal) for p in pairs] == [(1, 5, (1.6, 0.8)),
                                                                     (2, 9, (0.3, 2.3))]
    assert pairs[0].entry.start == (-0.7, 0.8, 0.0) and pairs[0].entry.bank_key == 'bank1'
    assert [(n, e.kind, e.query_id, e.choice) for n, e in pairs[0].steps] == [
        (6, 'pair_answer', 2, 0), (7, 'pair_answer', 3, 2), (8, 'pair_undo', 3, -1)]
    assert [(n, e.query_id) for n, e in pairs[1].steps] == [(10, 3)]
    line = json.loads(path.read_text().splitlines()[4])
    assert line['kind'] == 'pair' and line['goal'] == [1.6, 0.8] and line['map_key'] == 'map0'


def test_a_torn_pair_line_is_dropped_and_cut_before_the_next_append(tmp_path):
    path = journal_path(tmp_path, 's')
    j = Journal.open(path, ID)
    for e in _mixed()[:4]:
        j.append(e)
    mark = mark_path(path).read_bytes()
    j.append(_mixed()[4])
    j.close()
    path.write_bytes(path.read_bytes()[:-11])             # the pair answer's write cut short
    mark_path(path).write_bytes(mark)                     # ... so it was never acknowledged
    torn = Journal.open(path, ID)
    assert torn.torn and [p.steps for p in torn.pairs] == [[]]
    torn.append(_on_pair('pair_answer', 2, 1))
    torn.close()
    again = Journal.open(path, ID)
    assert not again.torn and [(n, e.choice) for n, e in again.pairs[0].steps] == [(6, 1)]


def test_a_version_1_journal_without_checksums_is_read_and_rewritten_as_version_3(tmp_path):
    path = journal_path(tmp_path, 'old')
    _v1_journal(path)
    old = Journal.open(path, ID)
    assert old.header['version'] == 3 and old.answers == [] and old.pairs == []
    assert old.recovery.upgraded == 1 and 'version-1 journal without checksums' in \
        old.recovery.text() and len(old.entries) == 2
    assert json.loads(path.read_text().splitlines()[1])['crc']     # checked from now on
    old.append(_answer(1, 1))
    old.append(_pair(1))
    old.close()
    again = Journal.open(path, ID)
    assert again.recovery.upgraded is None and again.recovery.text() == '0 lost'
    assert [(e.query_id, e.choice) for e in again.answers] == [(1, 1)]
    assert [p.line for p in again.pairs] == [5] and not path.with_suffix('.journal.tmp').exists()


def test_pair_lines_in_a_version_1_journal_and_unknown_versions_are_refused(tmp_path):
    path = journal_path(tmp_path, 'old')
    _v1_journal(path)
    with open(path, 'a') as fh:
        fh.write(json.dumps(dict(_pair(1).__dict__)) + '\n')
    with pytest.raises(JournalError, match="line 4: a 'pair' entry in a version-1 journal"):
        Journal.open(path, ID)
    head = {'format': 'pref_learning_ros.journal', 'version': 4, **ID}
    path.write_text(json.dumps(head) + '\n')
    with pytest.raises(JournalError, match='journal version 4, this code reads versions 1, 2, 3'):
        Journal.open(path, ID)


@pytest.mark.parametrize('lines, msg', [
    ([_pair(1), _answer(2)], "line 3: a plain-session 'answer' after robot-given pair 1"),
    ([_on_pair('pair_answer', 1)], "line 2: a 'pair_answer' before any robot-given pair"),
    ([_pair(1), _pair(3)], 'line 3: robot-given pair 3 opened after pair 1'),
    ([{'kind': 'pair', 'pair': 1, 'start': [0, 0], 'goal': [1, 1], 'bank_key': 'x',
       'map_key': 'y'}], 'line 2: bad journal entry'),
    ([{'kind': 'pair', 'pair': 0, 'start': [0, 0, 0], 'goal': [1, 1], 'bank_key': 'x',
       'map_key': 'y'}], 'line 2: bad journal entry'),
])
def test_misplaced_or_bad_pair_lines_are_refused_naming_the_line(tmp_path, lines, msg):
    path = journal_path(tmp_path, 's')
    write_journal(path, [e if isinstance(e, dict) else dict(e.__dict__) for e in lines])
    before = path.read_bytes()
    with pytest.raises(JournalError, match=msg):
        Journal.open(path, ID)
    assert path.read_bytes() == before


def test_a_misplaced_append_is_refused_and_not_written(tmp_path):
    path = journal_path(tmp_path, 's')
    j = Journal.open(path, ID)
    with pytest.raises(JournalError, match='before any robot-given pair'):
        j.append(_on_pair('pair_undo', 1))
    j.append(_pair(1))
    with pytest.raises(JournalError, match="plain-session 'undo' after"):
        j.append(Entry('undo', 1))
    assert len(path.read_text().splitlines()) == 2 and len(j.entries) == 1
    j.close()
