"""The array cache: aligned ``.npz`` files, memory-mapped reads, old files realigned, JSON."""

import numpy as np
from pref_learning_ros.cache import (ALIGN, cached_arrays, cached_json, load_arrays, read_json,
                                     save_arrays, StaleCacheError)
import pytest

ARRAYS = {'a': np.arange(7, dtype=np.int8), 'b': np.linspace(0.0, 1.0, 3003).reshape(1001, 3),
          'fortran': np.asfortranarray(np.arange(20.0).reshape(5, 4)), 'x': np.array([1.5])}


def test_every_array_is_aligned_and_maps_read_only_to_the_same_values(tmp_path):
    f = tmp_path / 'c.npz'
    save_arrays(f, 'k', {'s': 1}, ARRAYS)
    with np.load(f) as plain:                        # still a standard .npz
        assert set(plain.files) == set(ARRAYS) | {'__meta__'}
    mapped = load_arrays(f, 'k', tuple(ARRAYS), mmap=True)
    for name, a in ARRAYS.items():
        m = mapped[name]
        assert isinstance(m, np.memmap) and m.ctypes.data % ALIGN == 0
        assert np.array_equal(m, a) and m.dtype == a.dtype
        with pytest.raises(ValueError):
            m[...] = 0                               # read-only: a worker cannot corrupt it
    assert mapped['fortran'].flags.f_contiguous


def test_an_unaligned_file_from_np_savez_is_read_and_realigned_once(tmp_path):
    f = tmp_path / 'old.npz'
    save_arrays(f, 'k', {'s': 1}, ARRAYS)
    meta = np.load(f)['__meta__']
    np.savez(f, __meta__=meta, **ARRAYS)              # how files were written before
    before = load_arrays(f, 'k', tuple(ARRAYS), mmap=True)
    assert not all(isinstance(a, np.memmap) for a in before.values())     # fell back to reads
    got = cached_arrays(f, 'k', {'s': 1}, tuple(ARRAYS), build=pytest.fail, mmap=True)
    assert all(isinstance(a, np.memmap) for a in got.values())
    assert all(np.array_equal(got[n], ARRAYS[n]) for n in ARRAYS)


def test_a_corrupt_mapped_file_is_refused(tmp_path):
    f = tmp_path / 'c.npz'
    save_arrays(f, 'k', {}, ARRAYS)
    raw = bytearray(f.read_bytes())
    raw[len(raw) // 2] ^= 0xFF                        # a byte inside array b's data
    f.write_bytes(bytes(raw))
    with pytest.raises(StaleCacheError):
        load_arrays(f, 'k', tuple(ARRAYS), mmap=True)


def test_cached_json_reads_back_and_recomputes_a_torn_file(tmp_path):
    calls = []
    value, hit = cached_json(tmp_path, 'x', [1, 'a'], lambda: calls.append(1) or {'v': 2})
    assert (value, hit, calls) == ({'v': 2}, False, [1])
    assert cached_json(tmp_path, 'x', [1, 'a'], pytest.fail) == ({'v': 2}, True)
    (f,) = tmp_path.glob('x-*.json')
    f.write_text('{"v": ')
    assert read_json(tmp_path, 'x', [1, 'a']) is None
    assert cached_json(tmp_path, 'x', [1, 'a'], lambda: {'v': 3}) == ({'v': 3}, False)


def _resident_kib(path) -> int:
    """Return this process's resident KiB of the mappings of ``path`` (``/proc/self/smaps``)."""
    total, inside = 0, False
    with open('/proc/self/smaps') as fh:
        for line in fh:
            head = line.split()
            if head and '-' in head[0] and ':' not in head[0]:
                inside = line.rstrip().endswith(str(path))
            elif inside and line.startswith('Rss:'):
                total += int(head[1])
    return total


@pytest.mark.skipif(not __import__('os').path.exists('/proc/self/smaps'), reason='Linux only')
def test_verifying_a_mapped_pool_leaves_it_in_the_page_cache_not_resident(tmp_path):
    f = tmp_path / 'pool.npz'
    big = np.random.default_rng(0).normal(size=(1_000_000, 4))          # 32 MB
    save_arrays(f, 'k', {}, {'features': big})
    mapped = load_arrays(f, 'k', ('features',), mmap=True)['features']
    assert _resident_kib(f) < 4096                 # verified (every byte hashed), not resident
    assert float(mapped.sum()) == float(big.sum())
    assert _resident_kib(f) > 30_000               # the measure sees pages once they are used


def test_the_checksum_is_the_same_hashed_in_chunks(tmp_path, monkeypatch):
    from pref_learning_ros import cache
    f = tmp_path / 'c.npz'
    save_arrays(f, 'k', {}, ARRAYS)
    monkeypatch.setattr(cache, '_HASH_CHUNK', 1000)        # many chunks and releases per array
    mapped = load_arrays(f, 'k', tuple(ARRAYS), mmap=True)  # checks the stored checksum
    assert all(isinstance(a, np.memmap) for a in mapped.values())
    assert cache._checksum(mapped) == cache._checksum(dict(ARRAYS))


@pytest.mark.skipif(not __import__('os').path.exists('/proc/self/smaps'), reason='Linux only')
def test_release_mapped_hands_back_used_pages_and_the_data_stay(tmp_path):
    from pref_learning_ros.cache import release_mapped
    f = tmp_path / 'pool.npz'
    big = np.random.default_rng(1).normal(size=(1_000_000, 4))
    save_arrays(f, 'k', {}, {'features': big})
    mapped = load_arrays(f, 'k', ('features',), mmap=True)['features']
    total = float(mapped.sum())
    assert _resident_kib(f) > 30_000
    release_mapped()
    assert _resident_kib(f) < 4096
    assert float(mapped.sum()) == total == float(big.sum())      # read again, same bytes
