"""Executors: ordered results, a pool that persists, and Dask runs equal to local ones."""

import json
import os

from pref_learning_ros.cli import EXIT_INPUT, main
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.parallel import (current_executor, DaskExecutor,
                                                    LocalExecutor, make_executor,
                                                    SerialExecutor, use_executor)
from pref_learning_ros.experiments.simulation import run_records, SimulationConfig
import pytest

SMALL = ['simulate', '--scenario', 'mobile-s', '--runs', '5', '--iterations', '3',
         '--bank-size', '40', '--seed', '2', '--quiet']


def square_with_pid(x):
    return x * x, os.getpid()


def loaded_sources():
    """In a worker: the scenario sources its runs loaded (proof that runs ran there)."""
    from pref_learning_ros.experiments import simulation
    return sorted(simulation._WORKER_CACHE)


def worker_sources(cluster) -> list:
    from dask.distributed import Client
    with Client(cluster) as client:
        return sorted(s for v in client.run(loaded_sources).values() for s in v)


def test_serial_and_local_executors_keep_item_order_and_count_progress():
    items = list(range(23))
    for ex in (SerialExecutor(), LocalExecutor(2)):
        with ex:
            done = []
            out = ex.run_all(square_with_pid, items, done.append)
            assert [v for v, _ in out] == [i * i for i in items]
            assert sum(done) == len(items)


def test_local_executor_reuses_its_workers_across_calls():
    with LocalExecutor(2) as ex:
        first = {pid for _, pid in ex.run_all(square_with_pid, range(16))}
        second = {pid for _, pid in ex.run_all(square_with_pid, range(16))}
        assert os.getpid() not in first
        assert second <= first and len(first) <= 2       # the same processes, not new ones


def test_bad_executor_settings_are_refused():
    with pytest.raises(ValueError, match='jobs'):
        LocalExecutor(0)
    with pytest.raises(ValueError, match='scheduler address'):
        DaskExecutor('')
    assert isinstance(make_executor(1), SerialExecutor)
    assert isinstance(make_executor(3), LocalExecutor)


def test_use_executor_is_the_default_of_run_records_and_is_closed_after():
    scen = load_scenario('mobile-s')
    cfg = SimulationConfig(runs=4, iterations=2, bank_size=30)
    alone = run_records(scen, cfg, range(4))
    ex = LocalExecutor(2)
    with use_executor(ex):
        assert current_executor() is ex
        shared = run_records(scen, cfg, range(4))
        again = run_records(scen, cfg, range(4))
    assert current_executor() is None and ex._pool is None
    assert shared == alone and again == alone


def test_unreachable_scheduler_is_a_clear_error_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / 'r.json'
    rc = main(SMALL + ['--scheduler', 'tcp://127.0.0.1:9', '--out', str(out)])
    assert rc == EXIT_INPUT                      # an input that cannot be used
    assert 'cannot reach the Dask scheduler' in capsys.readouterr().err
    assert not out.exists()


@pytest.fixture(scope='module')
def dask_cluster():
    distributed = pytest.importorskip('dask.distributed')
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    try:
        yield cluster
    finally:
        cluster.close()


def test_simulate_through_a_dask_cluster_equals_the_local_run(tmp_path, dask_cluster):
    local, remote = tmp_path / 'local.json', tmp_path / 'dask.json'
    assert main(SMALL + ['--out', str(local)]) == 0
    assert main(SMALL + ['--scheduler', dask_cluster.scheduler_address,
                         '--out', str(remote)]) == 0
    assert remote.read_bytes() == local.read_bytes()
    assert len(json.loads(remote.read_text())['runs']) == 5
    assert len(dask_cluster.scheduler_info['workers']) == 2
    assert len(worker_sources(dask_cluster)) == 2           # both workers loaded mobile-s


def test_entropy_through_dask_equals_the_local_run(tmp_path, dask_cluster):
    args = SMALL + ['--method', 'entropy']
    local, remote = tmp_path / 'local.json', tmp_path / 'dask.json'
    assert main(args + ['--jobs', '2', '--out', str(local)]) == 0
    assert main(args + ['--scheduler', dask_cluster.scheduler_address,
                        '--out', str(remote)]) == 0
    assert remote.read_bytes() == local.read_bytes()


def _without_timings(value):
    """Drop the wall-clock ``seconds`` entries: everything else must match exactly."""
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items() if 'seconds' not in k}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def test_reproduce_quick_through_a_dask_cluster_equals_the_local_run(tmp_path, dask_cluster):
    pytest.importorskip('matplotlib')
    quick = ['reproduce', '--quick', '--quiet', '--env', 'mobile-s']
    assert main(quick + ['--jobs', '1', '--out', str(tmp_path / 'local')]) == 0
    assert main(quick + ['--scheduler', dask_cluster.scheduler_address,
                         '--out', str(tmp_path / 'dask')]) == 0
    local = json.loads((tmp_path / 'local' / 'results.json').read_text())
    remote = json.loads((tmp_path / 'dask' / 'results.json').read_text())
    assert local['environments']['mobile-s']['summary']          # something to compare
    assert _without_timings(remote) == _without_timings(local)
    # the Python API takes the scheduler too
    from pref_learning_ros.experiments.reproduce import reproduce
    api = reproduce(tmp_path / 'api', quick=True, envs=['mobile-s'],
                    scheduler=dask_cluster.scheduler_address)
    assert _without_timings(json.loads(json.dumps(api))) == _without_timings(local)


def test_empty_scheduler_address_is_refused(tmp_path, capsys):
    out = tmp_path / 'r.json'
    assert main(SMALL + ['--scheduler', '', '--out', str(out)]) == EXIT_INPUT
    assert 'scheduler address' in capsys.readouterr().err
    assert not out.exists()


def test_run_records_with_jobs_uses_worker_processes(monkeypatch):
    """``jobs > 1`` without an executor really runs in a pool (not silently in-process)."""
    from pref_learning_ros.experiments import simulation
    scen = load_scenario('mobile-s')
    cfg = SimulationConfig(runs=3, iterations=1, bank_size=20)
    used = []
    real = LocalExecutor.run_all

    def spy(self, fn, items, progress=None):
        used.append(self.jobs)
        return real(self, fn, items, progress)

    monkeypatch.setattr(LocalExecutor, 'run_all', spy)
    monkeypatch.setattr(simulation, 'run_once', None)       # in-process runs would fail
    recs = run_records(scen, cfg, range(3), jobs=2)
    assert used == [2] and [r['run'] for r in recs] == [0, 1, 2]
