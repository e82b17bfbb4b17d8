"""The reproduction's task stream: longest first, chunks cached as they finish, a dry run."""

import json

from pref_learning_ros.cli import main
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.parallel import SerialExecutor
from pref_learning_ros.experiments.reproduce import plan
from pref_learning_ros.experiments.reproduce.config import QUICK, RUN_SECONDS
from pref_learning_ros.experiments.reproduce.schedule import _tasks, plan_work, run_work
import pytest

pytest.importorskip('matplotlib')
QUICK_ARGS = ['reproduce', '--quick', '--quiet', '--jobs', '1', '--env', 'mobile-s']


def _no_bar(total, desc):
    return None, lambda: None


def test_tasks_are_sent_longest_first_and_every_run_once(tmp_path):
    work = plan_work(QUICK, {'mobile-s': load_scenario('mobile-s')}, tmp_path, ablations=True)
    todo = _tasks(work)
    costs = [c for c, _, _ in todo]
    assert costs == sorted(costs, reverse=True)
    # the most expensive method by the table goes first, and every run appears exactly once
    first = work.experiments[todo[0][1][1]]
    assert RUN_SECONDS[('mobile-s', first.label)] == max(
        RUN_SECONDS[('mobile-s', e.label)] for e in work.experiments)
    runs = [(w[1], w[2]) for _, w, _ in todo]
    assert len(runs) == len(set(runs)) == QUICK.runs * len(work.experiments)


class _Interrupted(SerialExecutor):
    """Stop with Ctrl-C after ``n`` finished tasks, as a user would."""

    def __init__(self, n):
        self.n = n

    def imap(self, fn, items):
        for k, res in enumerate(super().imap(fn, items)):
            if k == self.n:
                raise KeyboardInterrupt
            yield res


def test_an_interrupted_stream_keeps_every_finished_chunk(tmp_path):
    scen = {'mobile-s': load_scenario('mobile-s')}
    work = plan_work(QUICK, scen, tmp_path)
    with pytest.raises(KeyboardInterrupt):
        run_work(work, _Interrupted(QUICK.chunk + 1), _no_bar)
    files = list(tmp_path.glob('mobile-s-*.json'))
    assert len(files) == 1                           # the first chunk done, nothing torn
    again = plan_work(QUICK, scen, tmp_path)
    done = {e.label: len(e.records) for e in again.experiments}
    assert sum(done.values()) == QUICK.chunk
    records = json.loads(files[0].read_text())
    assert all(r['seconds'] >= 0 for r in records)   # each run keeps its CPU seconds
    # the rest completes from there, to the records of an uninterrupted stream
    run_work(again, SerialExecutor(), _no_bar)
    fresh = plan_work(QUICK, scen, tmp_path / 'fresh')
    run_work(fresh, SerialExecutor(), _no_bar)
    for a, b in zip(again.experiments, fresh.experiments):
        strip = [{k: v for k, v in r.items() if k != 'seconds'} for r in a.ordered()]
        assert strip == [{k: v for k, v in r.items() if k != 'seconds'} for r in b.ordered()]


def test_dry_run_lists_the_work_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / 'rep'
    assert main(QUICK_ARGS + ['--out', str(out), '--dry-run', '--ablations']) == 0
    text = capsys.readouterr().out
    for label in ('mobile-s/regret', 'mobile-s/entropy', 'mobile-s/sample-regret',
                  'mobile-s/random', 'total'):
        assert label in text
    assert '0/2' in text and not out.exists()
    assert main(QUICK_ARGS + ['--out', str(out)]) == 0
    lines = plan(out, quick=True, envs=['mobile-s'])
    row = next(line for line in lines if line.startswith('mobile-s/regret'))
    assert '2/2' in row and ' 0 ' in row                  # both chunks cached, no run to do


def test_a_reproduction_served_from_the_cache_writes_the_same_results(tmp_path):
    out = tmp_path / 'rep'
    assert main(QUICK_ARGS + ['--out', str(out)]) == 0
    first = (out / 'results.json').read_bytes()
    seconds = json.loads(first)['environments']['mobile-s']['seconds']
    assert seconds['regret'] > 0 and seconds['generalisation'] > 0
    assert main(QUICK_ARGS + ['--out', str(out)]) == 0
    assert (out / 'results.json').read_bytes() == first       # timings included


def test_a_worker_hands_back_its_pool_pages_when_it_moves_to_another_scenario(monkeypatch):
    from pref_learning_ros.experiments.reproduce import schedule
    released, done = [], []
    monkeypatch.setattr(schedule, '_LAST_TASK', [None])
    monkeypatch.setattr(schedule, 'release_mapped', lambda: released.append(len(done)))
    monkeypatch.setattr(schedule, 'worker_scenario', lambda source: source)
    monkeypatch.setattr(schedule, 'run_once', lambda scen, cfg, run: done.append((scen, run)))
    monkeypatch.setattr(schedule, 'solve_block', lambda case, w: done.append((case, len(w))))
    for task in [('run', 'driver', None, 0), ('run', 'driver', None, 1),
                 ('solve', 'driver-t1', [1, 2]), ('solve', 'driver-t1', [3]),
                 ('solve', 'driver-t2', [4]), ('run', 'driver', None, 2)]:
        schedule._task(task)
    assert done == [('driver', 0), ('driver', 1), ('driver-t1', 2), ('driver-t1', 1),
                    ('driver-t2', 1), ('driver', 2)]
    assert released == [0, 2, 4, 5]       # before the first task and at each switch only
