"""The Driver planner gives the 8c3b07f controls and rewards bit for bit (previous_planner)."""

import numpy as np
from pref_learning_ros.core.model import WeightSpace
from pref_learning_ros.environments.driver import lbfgsb
from pref_learning_ros.environments.driver.planner import DriverPlanner, Pool
from pref_learning_ros.environments.driver.simulator import (DriverEnv, feature_set,
                                                             random_controls)
from pref_learning_ros.experiments.reproduce.config import GEN_PLANNER
import previous_planner
import pytest

ENVS = {'driver': lambda: DriverEnv(feature_set('driver')),
        'extended-10': lambda: DriverEnv(feature_set('extended-10')),
        'extended-12': lambda: DriverEnv(feature_set('extended-12')),
        'driver-t3': lambda: DriverEnv(feature_set('extended-10'),
                                       human_x0=(0.0, 0.3, np.pi / 2, 0.41))}
SETTINGS = {'gen': (GEN_PLANNER, 12), 'default': ({}, 3)}      # planner settings, weights


def _planner(env_name: str, settings: dict) -> DriverPlanner:
    env = ENVS[env_name]()
    c = random_controls(np.random.default_rng(0), 20_000)
    return DriverPlanner(env, Pool(c, env.features(c)), **settings)


def _same(a: tuple, b: tuple) -> bool:
    return a[0].tobytes() == b[0].tobytes() and a[1] == b[1]


@pytest.mark.parametrize('env_name', sorted(ENVS))
@pytest.mark.parametrize('kind', sorted(SETTINGS))
def test_optimal_controls_are_bitwise_the_previous_ones(env_name, kind):
    settings, n = SETTINGS[kind]
    planner = _planner(env_name, settings)
    w = WeightSpace(planner.dim, 'sphere').sample(np.random.default_rng(len(env_name)), n)
    old = [previous_planner.optimal_controls(planner, row) for row in w]
    assert all(_same(planner.optimal_controls(row), o) for row, o in zip(w, old))
    controls, rewards = planner.optimal_controls_many(w)          # searched together
    assert all(_same((c, r), o) for c, r, o in zip(controls, rewards, old))
    assert isinstance(planner.optimal_controls(w[0])[1], float)


def test_scipy_fallback_gives_the_same_controls(monkeypatch):
    planner = _planner('extended-10', GEN_PLANNER)
    w = WeightSpace(planner.dim, 'sphere').sample(np.random.default_rng(5), 4)
    lockstep = planner.optimal_controls_many(w)
    monkeypatch.setattr(lbfgsb, 'LOCKSTEP', False)                # one minimize per start
    fallback = planner.optimal_controls_many(w)
    assert np.array_equal(lockstep[0], fallback[0]) and np.array_equal(lockstep[1], fallback[1])


@pytest.mark.parametrize('env_name', sorted(ENVS))
def test_reward_and_gradient_are_bitwise_the_previous_ones(env_name):
    env = ENVS[env_name]()
    rng = np.random.default_rng(1)
    c = random_controls(rng, 24)
    w = rng.standard_normal(env.dim)
    rows = rng.standard_normal((24, env.dim))
    for weights in (w, rows):
        r0, g0 = previous_planner.reward_and_grad(env, c, weights)
        r1, g1 = env._reward_and_grad(c, weights)
        assert r0.tobytes() == r1.tobytes() and g0.tobytes() == g1.tobytes()
        assert env._grad(c, weights).tobytes() == g0.tobytes()
        for k in (0, 23):                                  # one row alone: the same bits
            r, g = env._reward_and_grad(c[k:k + 1], weights if weights.ndim == 1 else
                                        weights[k:k + 1])
            assert r.tobytes() == r0[k:k + 1].tobytes() and g.tobytes() == g0[k:k + 1].tobytes()
    assert previous_planner.features(env, c).tobytes() == env.features(c).tobytes()


def test_bank_solves_in_blocks_give_the_one_weight_answers():
    from pref_learning_ros.environments.driver.bank import solve_all
    planner = _planner('driver', GEN_PLANNER)
    w = WeightSpace(planner.dim, 'sphere').sample(np.random.default_rng(9), 13)   # 10 + 3
    controls, rewards = solve_all(planner, w)
    one = [planner.optimal_controls(row) for row in w]
    assert all(_same((c, r), o) for c, r, o in zip(controls, rewards, one))
