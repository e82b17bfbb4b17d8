"""
Limit OpenBLAS to one thread around tiny linear algebra (best effort, Linux only).

scipy's L-BFGS-B on 10 variables makes thousands of tiny BLAS calls; a multi-threaded OpenBLAS
spends more time waking and spinning its threads than computing (measured here: 2.7x slower
per evaluation, and a second core kept busy). ``single_thread()`` finds the OpenBLAS builds
already loaded in the process (numpy's and scipy's wheels each bundle one), sets them to one
thread, and restores the previous counts on exit. Where nothing is found it does nothing.
``single_threaded_children()`` does the same for processes spawned inside it, through the
environment their BLAS reads when it loads.
"""

from __future__ import annotations

from contextlib import contextmanager
import ctypes
import os
from typing import Iterator

_NAMES = (('scipy_openblas_set_num_threads64_', 'scipy_openblas_get_num_threads64_'),
          ('scipy_openblas_set_num_threads', 'scipy_openblas_get_num_threads'),
          ('openblas_set_num_threads', 'openblas_get_num_threads'))
_HANDLES: list[tuple] | None = None


def _handles() -> list[tuple]:
    global _HANDLES
    if _HANDLES is None:
        found: dict[str, tuple] = {}
        try:
            with open('/proc/self/maps') as fh:
                paths = {ln.split()[-1] for ln in fh if 'openblas' in ln.lower() and '/' in ln}
        except OSError:
            paths = set()
        for path in sorted(paths):
            try:
                lib = ctypes.CDLL(path)
            except OSError:
                continue
            for set_name, get_name in _NAMES:
                if hasattr(lib, set_name) and hasattr(lib, get_name):
                    found[path] = (getattr(lib, set_name), getattr(lib, get_name))
                    break
        _HANDLES = list(found.values())
    return _HANDLES


@contextmanager
def single_thread() -> Iterator[None]:
    """Run the body with every loaded OpenBLAS set to one thread."""
    saved = []
    for set_fn, get_fn in _handles():
        try:
            n = int(get_fn())
            if n != 1:
                set_fn(1)
                saved.append((set_fn, n))
        except Exception:  # noqa: BLE001 - a foreign symbol: leave that library alone
            continue
    try:
        yield
    finally:
        for set_fn, n in saved:
            set_fn(n)


THREAD_VARS = ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')


@contextmanager
def single_threaded_children() -> Iterator[None]:
    """Start processes spawned in the block with one BLAS thread; restore the environment."""
    saved = {k: os.environ.get(k) for k in THREAD_VARS}
    os.environ.update(dict.fromkeys(THREAD_VARS, '1'))
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
