"""
Where experiment runs execute: in this process, a persistent local pool, or a Dask cluster.

Every executor has two methods that matter: ``imap(fn, items)`` applies a picklable
module-level ``fn`` to every item and yields ``(index, result)`` as each item *finishes* (out
of order, so a caller can store a finished chunk, or move a bar, without waiting for a slow
run; items start in the order given, so a caller that sorts them longest first gets the
shortest tail); ``run_all(fn, items, progress)`` collects ``imap`` in item order, calling
``progress(1)`` per finished item. Results do not depend on the executor: each run derives
its random streams from ``(seed, run)`` alone (``simulation.run_streams``) and the kernels pin
BLAS to one thread.

* ``SerialExecutor``: in this process (``jobs = 1``, the tests, scenarios built from a dict);
* ``LocalExecutor``: a ``spawn`` pool of ``jobs`` processes, started on first use and reused
  by every ``run_all`` until ``close``. Workers keep what they loaded (scenarios, the Driver
  1M-trajectory pool and 500k-pair pool, mapped read-only from the cache files) for the pool's
  whole life, so a multi-experiment run loads each pool once per worker, not once per chunk;
* ``DaskExecutor``: Dask distributed. ``'local'`` starts a ``LocalCluster`` of ``jobs`` worker
  processes (one thread each); any other address (``tcp://host:8786``) connects to a
  scheduler a user started with ``dask scheduler`` / ``dask worker``. ``warm(fn, arg)`` runs
  ``fn(arg)`` once on every worker, e.g. to load a scenario's read-only pools before the runs.

``use_executor`` makes an executor the default of ``run_records`` inside a ``with`` block, so a
whole reproduction shares one pool without threading it through every call.
"""

from __future__ import annotations

from contextlib import contextmanager
import multiprocessing as mp
import os
from typing import Any, Callable, Iterator, Optional, Sequence

from pref_learning_ros.core.blas_threads import single_threaded_children

Progress = Optional[Callable[[int], None]]
LOCAL_CLUSTER = 'local'
CONNECT_TIMEOUT = '10s'          # how long to wait for a scheduler before giving up

__all__ = ['current_executor', 'DaskExecutor', 'Executor', 'LOCAL_CLUSTER', 'LocalExecutor',
           'make_executor', 'SerialExecutor', 'use_executor']


class Executor:
    """The interface: ``run_all`` in item order, ``warm`` every worker, ``close`` (idempotent)."""

    jobs: int = 1

    def imap(self, fn: Callable[[Any], Any], items: Sequence[Any]
             ) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, fn(item))`` for every item as it finishes, started in item order."""
        raise NotImplementedError

    def run_all(self, fn: Callable[[Any], Any], items: Sequence[Any],
                progress: Progress = None) -> list[Any]:
        """Return ``[fn(item) for item in items]``, computed by ``imap``."""
        items = list(items)
        out: list[Any] = [None] * len(items)
        for i, res in self.imap(fn, items):
            out[i] = res
            if progress:
                progress(1)
        return out

    def warm(self, fn: Callable[[Any], Any], arg: Any) -> None:
        """Run ``fn(arg)`` once in every worker (default: nothing to warm)."""

    def close(self) -> None:
        """Release the workers once their work is done (default: none)."""

    def terminate(self) -> None:
        """Stop the workers now, mid-work (after an error or Ctrl-C; default: ``close``)."""
        self.close()

    def __enter__(self) -> 'Executor':
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
        else:
            self.terminate()


class SerialExecutor(Executor):
    """Run every item in this process, in order."""

    def imap(self, fn, items):
        for i, item in enumerate(items):
            yield i, fn(item)


def _indexed(args: tuple[Callable[[Any], Any], int, Any]) -> tuple[int, Any]:
    fn, i, item = args
    return i, fn(item)


class LocalExecutor(Executor):
    """A ``spawn`` pool of ``jobs`` processes, started lazily and reused until ``close``."""

    def __init__(self, jobs: int) -> None:
        if jobs < 1:
            raise ValueError(f'jobs must be >= 1, got {jobs}')
        self.jobs = int(jobs)
        self._pool = None

    @property
    def pool(self):
        if self._pool is None:
            # one BLAS thread per worker: a second one only spins on the other worker's core
            # (the Driver planner's pool look-up runs outside its single-thread block)
            with single_threaded_children():
                self._pool = mp.get_context('spawn').Pool(self.jobs)
        return self._pool

    def imap(self, fn, items):
        work = [(fn, i, item) for i, item in enumerate(items)]
        # one item per message: items are runs of a second or more, and a batch of several
        # would hold a long run back behind the short ones sent with it
        yield from self.pool.imap_unordered(_indexed, work, chunksize=1)

    def warm(self, fn, arg):
        # a pool cannot address each worker; the first items load what they need instead
        return None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool.join()
            self._pool = None

    def terminate(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


class DaskExecutor(Executor):
    """Dask distributed: a ``LocalCluster`` (address ``'local'``) or a running scheduler."""

    def __init__(self, address: str, jobs: int = 1) -> None:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError as exc:            # pragma: no cover - it is in requirements.txt
            raise RuntimeError('--scheduler needs dask[distributed]: pip install '
                               "'dask[distributed]'") from exc
        if not address or not isinstance(address, str):
            raise ValueError(f"a scheduler address ('local' or tcp://host:port), got "
                             f'{address!r}')
        self._cluster = None
        if address == LOCAL_CLUSTER:
            if jobs < 1:
                raise ValueError(f'jobs must be >= 1, got {jobs}')
            self._cluster = LocalCluster(n_workers=int(jobs), threads_per_worker=1,
                                         processes=True, dashboard_address=None)
            self.client = Client(self._cluster)
        else:
            try:
                self.client = Client(address, timeout=CONNECT_TIMEOUT)
            except (OSError, ValueError) as exc:
                raise ValueError(f'cannot reach the Dask scheduler at {address!r}: {exc}'
                                 ) from None
        self.jobs = max(1, len(self.client.scheduler_info().get('workers', {})))

    def imap(self, fn, items):
        from dask.distributed import as_completed
        work = [(fn, i, item) for i, item in enumerate(items)]
        # earlier items get higher priority, so the scheduler starts them first
        futures = [self.client.submit(_indexed, w, pure=False, priority=len(work) - k)
                   for k, w in enumerate(work)]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            for fut in futures:
                fut.release()

    def warm(self, fn, arg):
        self.client.run(fn, arg)

    def close(self) -> None:
        if getattr(self, 'client', None) is not None:
            self.client.close()
            self.client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def make_executor(jobs: int = 1, scheduler: Optional[str] = None) -> Executor:
    """
    Return the executor for ``--jobs`` and ``--scheduler``.

    No scheduler: ``SerialExecutor`` for one job, else ``LocalExecutor`` (plain local
    processes, no extra service). ``scheduler='local'``: a Dask ``LocalCluster`` of ``jobs``
    workers; any other value is a Dask scheduler address.
    """
    if jobs < 1:
        jobs = os.cpu_count() or 1
    if scheduler is not None:
        return DaskExecutor(scheduler, jobs)
    return SerialExecutor() if jobs == 1 else LocalExecutor(jobs)


_CURRENT: list[Executor] = []


def current_executor() -> Optional[Executor]:
    """Return the executor of the innermost ``use_executor`` block, or None."""
    return _CURRENT[-1] if _CURRENT else None


@contextmanager
def use_executor(executor: Executor) -> Iterator[Executor]:
    """Make ``executor`` the default of ``run_records`` in the block (closed on exit)."""
    _CURRENT.append(executor)
    done = False
    try:
        yield executor
        done = True
    finally:
        _CURRENT.pop()
        if done:
            executor.close()
        else:
            executor.terminate()
