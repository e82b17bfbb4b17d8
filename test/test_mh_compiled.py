"""The compiled MH walk: it decides nearly every step itself, and it can be switched off."""

import numpy as np
from pref_learning_ros.core import mh, mh_compiled
from pref_learning_ros.core.mh import _log_sigmoid, _tolerance, MHSettings
import pytest


def _accepted(psi, cone=None, seed=0):
    """Run the compiled walk as ``core.mh`` does, counting the exact (numpy) evaluations."""
    d = psi.shape[1]
    s = MHSettings()
    rng = np.random.default_rng(seed)
    steps = rng.normal(scale=s.step, size=(s.burn + s.thin * s.samples, d))
    log_u = np.log(rng.random(len(steps)))
    calls = []

    def log_target(w):
        calls.append(w)
        return float(_log_sigmoid(psi @ w).sum())

    chain = mh._Exact(log_target, float(_log_sigmoid(np.zeros(len(psi))).sum()), steps, log_u,
                      cone)
    acc = mh._compiled_accepted(mh_compiled.walk_kernel(), chain, psi, np.empty((0, d)))
    assert chain.accepted == acc.tolist()          # the kernel's and the exact test's, in order
    return acc, len(calls), len(steps)


def _loop_accepted(psi, cone=None, seed=0):
    """Return the step-by-step loop's accepted step indices (``test/previous_mh.py``'s loop)."""
    d = psi.shape[1]
    s = MHSettings()
    rng = np.random.default_rng(seed)
    steps = rng.normal(scale=s.step, size=(s.burn + s.thin * s.samples, d))
    log_u = np.log(rng.random(len(steps)))
    x, lx, out = np.zeros(d), float(_log_sigmoid(np.zeros(len(psi))).sum()), []
    for t, st in enumerate(steps):
        y = x + st
        if y @ y <= 1.0 and (cone is None or np.all(cone @ y >= 0.0)):
            ly = float(_log_sigmoid(psi @ y).sum())
            if log_u[t] < ly - lx:
                x, lx = y, ly
                out.append(t)
    return np.array(out, dtype=np.intp)


@pytest.fixture(autouse=True)
def compiled():
    if mh_compiled.walk_kernel() is None:
        pytest.fail('numba is a dependency (requirements.txt): the compiled walk must load')


def test_the_kernel_decides_nearly_every_step_and_accepts_the_loops_steps():
    psi = np.random.default_rng(4).normal(scale=3.0, size=(10, 4))
    acc, exact, n = _accepted(psi)
    assert np.array_equal(acc, _loop_accepted(psi))
    assert 0.2 * n < len(acc) < n           # a real chain: some accepted, some rejected
    assert exact <= n // 100                # the numpy fallback is the rare case


def test_a_wide_margin_sends_every_step_to_the_exact_test_with_the_same_result(monkeypatch):
    monkeypatch.setattr(mh, '_MARGIN', np.inf)
    psi = np.random.default_rng(5).normal(scale=3.0, size=(6, 4))
    cone = np.vstack((np.ones(4), np.eye(4)[:1]))
    acc, exact, n = _accepted(psi, cone)
    assert np.array_equal(acc, _loop_accepted(psi, cone))
    assert exact > n // 10                  # every proposal in the ball and cone is evaluated


def test_tolerance_is_the_one_core_mh_uses():
    psi = np.random.default_rng(1).normal(size=(5, 3))
    same = np.random.default_rng(2).normal(size=(2, 3))
    assert _tolerance(psi, same) == pytest.approx(
        mh._MARGIN * (8.0 + 4.0 * (np.abs(psi).sum() + np.abs(same).sum()) + 28.0))


def test_the_switch_turns_the_compiled_walk_off(monkeypatch):
    mh_compiled.walk_kernel.cache_clear()
    monkeypatch.setenv('PREF_LEARNING_ROS_JIT', '0')
    try:
        assert mh_compiled.walk_kernel() is None
        psi = np.random.default_rng(6).normal(scale=3.0, size=(4, 4))
        off = mh.mh_samples(psi, 4, np.random.default_rng(1))
    finally:
        mh_compiled.walk_kernel.cache_clear()
        monkeypatch.delenv('PREF_LEARNING_ROS_JIT')
    assert mh_compiled.walk_kernel() is not None
    assert np.array_equal(off, mh.mh_samples(psi, 4, np.random.default_rng(1)))


def test_a_kernel_that_fails_to_compile_leaves_the_numpy_walk(monkeypatch, caplog):
    import numba

    def broken(**_):
        def wrap(_fn):
            def fail(*_a):
                raise RuntimeError('cannot cache function: no locator available')
            return fail
        return wrap

    mh_compiled.walk_kernel.cache_clear()
    monkeypatch.setattr(numba, 'njit', broken)
    try:
        assert mh_compiled.walk_kernel() is None
        psi = np.random.default_rng(7).normal(scale=3.0, size=(4, 4))
        off = mh.mh_samples(psi, 4, np.random.default_rng(2))
    finally:
        monkeypatch.undo()
        mh_compiled.walk_kernel.cache_clear()
    assert 'could not compile the MH walk (cache=True)' in caplog.text
    assert 'could not compile the MH walk (cache=False)' in caplog.text
    assert mh_compiled.walk_kernel() is not None
    assert np.array_equal(off, mh.mh_samples(psi, 4, np.random.default_rng(2)))
