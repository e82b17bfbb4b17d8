"""
Files computed once and read back: verified ``.npz`` arrays and JSON results, written atomically.

Two kinds of cache share the rules here: a file is named and keyed by a hash of everything that
changes its content; a file that is torn, corrupt or built for other settings is reported and
recomputed, never used; every write goes to a temporary file first and is renamed into place.

- ``cached_arrays``: numpy arrays (the Driver pool and bank) with a key and a checksum, under
  ``cache_dir()`` (``$PREF_LEARNING_CACHE``, default ``~/.cache/pref_learning_ros``);
- ``cached_json``: a JSON value (the reproduction's run chunks and results) in a given folder.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import mmap
import os
from pathlib import Path as FsPath
import tempfile
from typing import Any, Callable, Optional, Sequence
import weakref
import zipfile

import numpy as np

__all__ = ['cache_dir', 'CACHE_ENV', 'cached_arrays', 'cached_json', 'content_key', 'json_key',
           'json_path', 'load_arrays', 'read_json', 'release_mapped', 'save_arrays',
           'StaleCacheError', 'write_json']

log = logging.getLogger(__name__)

CACHE_ENV = 'PREF_LEARNING_CACHE'


class StaleCacheError(RuntimeError):
    """A cache file that cannot be used: unreadable, corrupt, or built for other settings."""


def cache_dir() -> FsPath:
    """Return the cache folder: ``$PREF_LEARNING_CACHE`` or ``~/.cache/pref_learning_ros``."""
    env = os.environ.get(CACHE_ENV)
    return FsPath(env).expanduser() if env else FsPath.home() / '.cache' / 'pref_learning_ros'


def content_key(settings: dict[str, Any], code_version: str) -> str:
    """SHA-256 of the canonical JSON of ``settings`` plus the writer's ``code_version``."""
    text = json.dumps({'code_version': code_version, **settings}, sort_keys=True,
                      separators=(',', ':'), default=float)
    return hashlib.sha256(text.encode()).hexdigest()


def _checksum(arrays: dict[str, np.ndarray]) -> str:
    """
    Return the SHA-256 of the arrays' names, dtypes, shapes and bytes.

    A memory-mapped array is hashed ``_HASH_CHUNK`` bytes at a time, and the pages hashed are
    handed back (``_release``): verifying a pool then leaves it in the page cache, shared,
    rather than resident in every worker that verified it (which made a worker that had
    verified the twelve Driver pools count 1.6 GB of them in its RSS).
    """
    h = hashlib.sha256()
    for name in sorted(arrays):
        orig = arrays[name]
        a = np.ascontiguousarray(orig)
        h.update(f'{name}:{a.dtype.str}:{a.shape}'.encode())
        data = memoryview(a).cast('B')
        mapped = isinstance(orig, np.memmap) and orig.flags.c_contiguous
        step = _HASH_CHUNK if mapped else max(len(data), 1)
        for lo in range(0, len(data), step):
            h.update(data[lo:lo + step])
            if mapped:
                _release(orig, lo + step)
    return h.hexdigest()


_HASH_CHUNK = 1 << 24      # bytes of a mapped array hashed between two releases


def _release(a: np.memmap, upto: int) -> None:
    """Drop this process's pages of ``a``'s mapping up to data byte ``upto`` (kept in cache)."""
    mm = getattr(a, '_mmap', None)
    if mm is None or not hasattr(mm, 'madvise') or not hasattr(mmap, 'MADV_DONTNEED'):
        return
    start = a.offset - a.offset % mmap.ALLOCATIONGRANULARITY   # where numpy's mapping begins
    end = min(a.offset - start + upto, len(mm))
    end -= end % mmap.PAGESIZE
    if end > 0:
        mm.madvise(mmap.MADV_DONTNEED, 0, end)


def save_arrays(path: FsPath, key: str, settings: dict[str, Any],
                arrays: dict[str, np.ndarray]) -> None:
    """Write ``arrays`` with their key, settings and checksum, atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = json.dumps({'key': key, 'settings': settings, 'checksum': _checksum(arrays)},
                      sort_keys=True, default=float)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + '.', suffix='.tmp')
    try:
        with os.fdopen(fd, 'wb') as fh:
            _write_aligned(fh, {'__meta__': np.array(meta), **arrays})
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


ALIGN = 64           # bytes: the data of every array in a cache file starts on this boundary


def _write_aligned(fh, arrays: dict[str, np.ndarray]) -> None:
    """
    Write an ``.npz`` that ``np.load`` reads, with every array's data ``ALIGN``-aligned.

    ``np.savez`` leaves members at arbitrary offsets; a memory map of an unaligned array is
    legal but numpy's BLAS paths refuse it (a 1M × 10 product got 2.7× slower). A padding
    field in each member's local header (id 0xD935, as zipalign writes) moves its data onto the
    boundary; the ``.npy`` header is itself padded to a multiple of 64 bytes.
    """
    with zipfile.ZipFile(fh, 'w', compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
        for name, arr in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asanyarray(arr), allow_pickle=False)
            info = zipfile.ZipInfo(name + '.npy', date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_STORED
            start = fh.tell() + 30 + len(info.filename.encode()) + 4
            pad = -start % ALIGN
            info.extra = b'\x35\xd9' + pad.to_bytes(2, 'little') + bytes(pad)
            zf.writestr(info, buf.getbuffer())


def _mapped(path: FsPath, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """
    Map the arrays of an uncompressed ``.npz`` read-only, in place, without reading them.

    ``np.savez`` stores each ``.npy`` member uncompressed, so its data is a contiguous run
    of the file: every process that maps it shares one copy in the page cache, where
    ``np.load`` would give each its own. A compressed member is read normally.
    """
    out = {}
    with zipfile.ZipFile(path) as zf, open(path, 'rb') as fh:
        for n in names:
            info = zf.getinfo(n + '.npy')
            if info.compress_type != zipfile.ZIP_STORED:
                out[n] = np.load(zf.open(info), allow_pickle=False)
                continue
            fh.seek(info.header_offset)
            local = fh.read(30)              # the member's local header: name and extra sizes
            start = info.header_offset + 30 + int.from_bytes(local[26:28], 'little') \
                + int.from_bytes(local[28:30], 'little')
            fh.seek(start)
            version = np.lib.format.read_magic(fh)
            read = {(1, 0): np.lib.format.read_array_header_1_0,
                    (2, 0): np.lib.format.read_array_header_2_0}.get(version)
            if read is None:
                raise ValueError(f'{n}: .npy format {version} is not mapped')
            shape, fortran, dtype = read(fh)
            if dtype.hasobject:
                raise ValueError(f'{n}: object arrays cannot be mapped')
            if fh.tell() % ALIGN:
                raise ValueError(f'{n}: data not {ALIGN}-byte aligned (an older file)')
            out[n] = np.memmap(path, dtype=dtype, mode='r', offset=fh.tell(), shape=shape,
                               order='F' if fortran else 'C')
            _LIVE_MAPS[:] = [r for r in _LIVE_MAPS if r() is not None] + [weakref.ref(out[n])]
    return out


_LIVE_MAPS: list[weakref.ref] = []      # the arrays ``_mapped`` gave out (arrays are unhashable)


def release_mapped() -> None:
    """
    Hand back this process's resident pages of every array mapped from a cache file.

    The data stay in the page cache, shared; the next read maps them again without I/O, with
    the same bytes. A worker calls this after each task, so its RSS holds the pools of the task
    at hand rather than every pool it has ever read (a reproduction worker reached 1.8 GB).
    """
    for ref in list(_LIVE_MAPS):
        a = ref()
        if a is not None:
            _release(a, a.nbytes)


def _mapped_or_none(path: FsPath, names: tuple[str, ...]) -> Optional[dict[str, np.ndarray]]:
    """Map the arrays (``_mapped``), or return None to read them normally if that fails."""
    try:
        return _mapped(path, names)
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        log.debug('%s: not mapped (%s); reading it', path, exc)
        return None


def load_arrays(path: FsPath, key: str, names: tuple[str, ...], mmap: bool = False
                ) -> dict[str, np.ndarray]:
    """
    Read and verify a cache file; raise ``StaleCacheError`` if it cannot be trusted.

    ``mmap``: map the arrays read-only instead of reading them (``_mapped``), so the worker
    processes of an experiment share one copy of a large pool. They are verified either way.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data['__meta__']))
            arrays = _mapped_or_none(path, names) if mmap else None
            if arrays is None:
                arrays = {n: data[n] for n in names}
    except FileNotFoundError:
        raise
    except Exception as exc:  # noqa: BLE001 - zip, npy, JSON or key errors: all mean corrupt
        raise StaleCacheError(f'{path}: unreadable or corrupt ({type(exc).__name__}: {exc})'
                              ) from None
    if meta.get('key') != key:
        raise StaleCacheError(f'{path}: built for other settings (key {meta.get("key")!r})')
    if meta.get('checksum') != _checksum(arrays):
        raise StaleCacheError(f'{path}: checksum mismatch (the file is corrupt)')
    return arrays


def cached_arrays(path: FsPath, key: str, settings: dict[str, Any], names: tuple[str, ...],
                  build: Callable[[], dict[str, np.ndarray]], rebuild: bool = False,
                  mmap: bool = False) -> dict[str, np.ndarray]:
    """Load ``path`` if it is valid for ``key``; otherwise build, save and return the arrays."""
    if not rebuild:
        try:
            arrays = load_arrays(path, key, names, mmap)
            if mmap and not all(isinstance(a, np.memmap) for a in arrays.values()):
                save_arrays(path, key, settings, arrays)    # an older, unaligned file: realign
                arrays = load_arrays(path, key, names, mmap)
            return arrays
        except FileNotFoundError:
            pass
        except StaleCacheError as exc:
            log.warning('%s; rebuilding', exc)
            path.unlink(missing_ok=True)
    arrays = build()
    save_arrays(path, key, settings, arrays)
    return arrays


def json_key(*parts: Any) -> str:
    """Return a 16-hex-digit SHA-256 key of the canonical JSON of ``parts``."""
    text = json.dumps(list(parts), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def json_path(folder: FsPath, name: str, parts: Sequence[Any]) -> FsPath:
    """Return the file that holds the JSON value keyed by ``parts``: ``<name>-<key>.json``."""
    return folder / f'{name}-{json_key(*parts)}.json'


def read_json(folder: FsPath, name: str, parts: Sequence[Any],
              check: Callable[[Any], bool] = lambda value: True) -> Optional[Any]:
    """Return the stored value keyed by ``parts``, or None if missing, torn or foreign."""
    f = json_path(folder, name, parts)
    if not f.is_file():
        return None
    try:
        value = json.loads(f.read_text())
        if check(value):
            return value
    except (ValueError, KeyError, TypeError):
        pass                                           # a torn or foreign file: recompute
    return None


def write_json(folder: FsPath, name: str, parts: Sequence[Any], value: Any) -> None:
    """Store ``value`` keyed by ``parts``, atomically (a temporary file, then a rename)."""
    folder.mkdir(parents=True, exist_ok=True)
    f = json_path(folder, name, parts)
    tmp = f.with_name(f'{f.name}.{os.getpid()}.tmp')      # two writers never share one
    tmp.write_text(json.dumps(value))
    os.replace(tmp, f)


def cached_json(folder: FsPath, name: str, parts: Sequence[Any], compute: Callable[[], Any],
                check: Callable[[Any], bool] = lambda value: True) -> tuple[Any, bool]:
    """
    Return ``(compute(), False)``, stored as ``<folder>/<name>-<json_key(*parts)>.json``.

    The next call reads the file back instead and returns ``(value, True)``, unless the file is
    torn or foreign (unreadable, or ``check`` refuses it), in which case it is recomputed.
    """
    value = read_json(folder, name, parts, check)
    if value is not None:
        return value, True
    value = compute()
    write_json(folder, name, parts, value)
    return value, False
