"""
The Driver and Extended Driver environments: one driving situation, its features and gradient.

``DriverEnv`` ties together the dynamics (``dynamics``: the batched closed-form rollout of the
robot's 10 controls and its reverse mode) and the features (``features``: lane, speed, heading,
collision and the Extended Driver's six or eight more, each divided by its std over random
controls). The Driver features are those of EAL (Bıyık and Sadigh's code the paper builds on);
the Extended Driver adds the distance along the road, lateral movement, lateral and angular
accelerations, the minimum speed and the minimum distance to the other car (d = 10, or 12 under
the other reading of the paper's list).

The gradient of any linear combination of features with respect to the 10 controls is derived
by hand (reverse mode through the 50 Euler steps, ``dynamics.backprop``). The names of both
modules are re-exported here, so ``simulator`` stays the one import for the Driver simulator.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
from pref_learning_ros.environments.driver.dynamics import (backprop, BLOCK_STEPS,
                                                            check_controls, DT, euler_rollout,
                                                            FRICTION, human_schedule, HUMAN_X0,
                                                            LANE_WIDTH, LANES, N_BLOCKS,
                                                            N_CONTROLS, random_controls,
                                                            ROBOT_X0, Rollout, rollout, STEPS)
from pref_learning_ros.environments.driver.features import (ALL_FEATURES, DRIVER_FEATURES,
                                                            EXTENDED_FEATURES, FEATURE_DOCS,
                                                            feature_set, features_and_adjoints,
                                                            NORMALISATION)

__all__ = ['ALL_FEATURES', 'BLOCK_STEPS', 'check_controls', 'DRIVER_FEATURES', 'DriverEnv', 'DT',
           'euler_rollout', 'EXTENDED_FEATURES', 'FEATURE_DOCS', 'feature_set', 'FRICTION',
           'HUMAN_X0', 'human_schedule', 'LANE_WIDTH', 'LANES', 'N_BLOCKS', 'N_CONTROLS',
           'NORMALISATION', 'random_controls', 'ROBOT_X0', 'Rollout', 'rollout', 'STEPS']


class DriverEnv:
    """
    One Driver situation: robot and human start states, and which features to compute.

    ``features`` is a sequence of names from ``ALL_FEATURES``; ``human_x0`` sets the other car's
    start (the generalisation test cases change it and keep the training normalisation).
    """

    def __init__(self, features: Sequence[str] = DRIVER_FEATURES,
                 human_x0: Sequence[float] = HUMAN_X0, robot_x0: Sequence[float] = ROBOT_X0):
        unknown = [f for f in features if f not in NORMALISATION]
        if unknown:
            raise ValueError(f'unknown Driver feature(s) {unknown}; known: '
                             f"{', '.join(ALL_FEATURES)}")
        if len(features) == 0 or len(set(features)) != len(features):
            raise ValueError(f'Driver features must be a non-empty list without repeats, got '
                             f'{list(features)}')
        for what, s in (('human_x0', human_x0), ('robot_x0', robot_x0)):
            if len(s) != 4 or not np.all(np.isfinite(np.asarray(s, dtype=float))):
                raise ValueError(f'{what} must be 4 finite numbers (x, y, heading, speed), '
                                 f'got {list(s)}')
        self.feature_names = tuple(features)
        self.dim = len(self.feature_names)
        self.human_x0 = tuple(float(a) for a in human_x0)
        self.robot_x0 = tuple(float(a) for a in robot_x0)
        self.scale = np.array([NORMALISATION[f] for f in self.feature_names])
        self.human = euler_rollout(self.human_x0, human_schedule(self.human_x0[3]))  # (50, 4)

    def settings(self) -> dict:
        """Everything that determines this environment's features (for cache keys)."""
        return {'features': list(self.feature_names), 'human_x0': list(self.human_x0),
                'robot_x0': list(self.robot_x0),
                'normalisation': [float(s) for s in self.scale]}

    def simulate(self, controls: np.ndarray) -> np.ndarray:
        """Robot post-step states for a batch, (N, 50, 4): x, y, heading, speed."""
        return rollout(check_controls(controls), self.robot_x0).recorded()

    def features(self, controls: np.ndarray, chunk: int = 50_000) -> np.ndarray:
        """Normalised features of a batch of control vectors, (N, d); (d,) for one vector."""
        single = np.asarray(controls).ndim == 1
        c = check_controls(controls)
        out = np.empty((c.shape[0], self.dim))
        for lo in range(0, c.shape[0], chunk):
            out[lo:lo + chunk] = self._features(rollout(c[lo:lo + chunk], self.robot_x0))[0]
        return out[0] if single else out

    def reward(self, controls: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """``φ(controls) · w`` for a batch, (N,)."""
        return self.features(controls) @ np.asarray(weights, dtype=float)

    def reward_and_grad(self, controls: np.ndarray, weights: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
        """
        Reward ``φ·w`` (N,) and its gradient w.r.t. the controls (N, 10).

        ``weights`` is one (d,) vector or one row per control vector (N, d).
        """
        return self._reward_and_grad(check_controls(controls), weights)

    def _reward_and_grad(self, c: np.ndarray, weights: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
        """``reward_and_grad`` for controls already checked (the optimiser's inner loop)."""
        return self._reward_grad_features(c, weights)[:2]

    def _reward_grad_features(self, c: np.ndarray, weights: np.ndarray
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``_reward_and_grad`` and the features (N, d) the reward was summed from."""
        w = np.asarray(weights, dtype=float)
        # one weight vector: every feature's coefficient is one float, not an (N, 1) column;
        # einsum broadcasts a (1, d) row as broadcast_to does (stride 0)
        wn = w[None, :] if w.ndim == 1 else np.broadcast_to(w, (c.shape[0], self.dim))
        ro = rollout(c, self.robot_x0)
        phi, adj = self._features(ro, coef=w if w.ndim == 1 else wn)
        return np.einsum('nd,nd->n', phi, wn), backprop(ro, *adj), phi

    def _grad(self, c: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Return the gradient of ``_reward_and_grad`` alone (its features are not summed)."""
        ro = rollout(c, self.robot_x0)
        return backprop(ro, *features_and_adjoints(self.feature_names, self.scale, ro,
                                                   self.human, w, values=False)[1])

    def jacobian(self, controls: np.ndarray) -> np.ndarray:
        """``∂φ/∂controls`` for a batch, (N, d, 10)."""
        c = check_controls(controls)
        ro = rollout(c, self.robot_x0)
        out = np.empty((c.shape[0], self.dim, N_CONTROLS))
        for k in range(self.dim):
            coef = np.zeros((c.shape[0], self.dim))
            coef[:, k] = 1.0
            out[:, k] = backprop(ro, *self._features(ro, coef=coef)[1])
        return out

    def _features(self, ro: Rollout, coef: Optional[np.ndarray] = None
                  ) -> tuple[np.ndarray, Optional[list[np.ndarray]]]:
        """Features (N, d); with ``coef`` also the adjoints (see ``features_and_adjoints``)."""
        return features_and_adjoints(self.feature_names, self.scale, ro, self.human, coef)
