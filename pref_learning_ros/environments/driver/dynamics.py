"""
The Driver cars' dynamics: controls, the closed-form batched rollout and its reverse mode.

Two cars on a three-lane road (lanes are vertical lines at x ∈ {−0.17, 0, 0.17}). Both follow
the unicycle with friction, integrated by explicit Euler with dt = 0.1 for T = 50 steps::

    x' = x + dt v cos θ,   y' = y + dt v sin θ,   θ' = θ + dt v u0,   v' = v + dt (u1 − v)

The robot's 10 controls are 5 blocks of ``(steer, accel)``, each held for 10 steps, all in
[−1, 1]. The human car follows a fixed schedule: straight, steer left, steer right, then 30 %
faster. As in EAL, only the *post-step* states t = 1..50 are recorded: including the initial
state would change the features and break the EAL normalisation constants.

Everything is vectorised over a batch of N control vectors. The recursion is unrolled in closed
form: the speed is linear in the accelerations, and heading and position are cumulative sums
over time, so a batch is simulated without a Python loop over samples or steps. ``backprop``
is the hand-derived reverse mode through the 50 Euler steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ['backprop', 'BLOCK_STEPS', 'check_controls', 'DT', 'euler_rollout', 'FRICTION',
           'HUMAN_X0', 'human_schedule', 'LANE_WIDTH', 'LANES', 'N_BLOCKS', 'N_CONTROLS',
           'random_controls', 'ROBOT_X0', 'Rollout', 'rollout', 'STEPS']

DT = 0.1
STEPS = 50
N_BLOCKS = 5
BLOCK_STEPS = STEPS // N_BLOCKS
N_CONTROLS = 2 * N_BLOCKS
FRICTION = 1.0
LANES = (-0.17, 0.0, 0.17)
LANE_WIDTH = 0.17
ROBOT_X0 = (0.0, -0.3, np.pi / 2, 0.4)
HUMAN_X0 = (0.17, 0.0, np.pi / 2, 0.41)


def check_controls(controls: Sequence[float] | np.ndarray, *, name: str = 'controls'
                   ) -> np.ndarray:
    """
    Validate one control vector (10,) or a batch (N, 10); return a float64 (N, 10) array.

    Raises ``ValueError`` for the wrong length, non-finite entries or entries outside [−1, 1].
    """
    try:
        c = np.asarray(controls, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f'{name} must be numbers: {exc}') from None
    if c.ndim not in (1, 2) or c.shape[-1] != N_CONTROLS:
        raise ValueError(f'{name} must have {N_CONTROLS} entries (5 blocks of steer, accel), '
                         f'got shape {c.shape}')
    c = np.atleast_2d(c)
    if not np.all(np.isfinite(c)):
        raise ValueError(f'{name} contain NaN or infinite values')
    worst = float(np.max(np.abs(c))) if c.size else 0.0
    if worst > 1.0 + 1e-12:
        row, col = np.unravel_index(int(np.argmax(np.abs(c))), c.shape)
        raise ValueError(f'{name} must lie in [-1, 1]; row {row} entry {col} is '
                         f'{c[row, col]!r}')
    return c


def human_schedule(v0: float) -> np.ndarray:
    """Return the human car's controls per step, (50, 2): steer and accel (the EAL schedule)."""
    u = np.zeros((STEPS, 2))
    u[:, 1] = v0
    u[10:20, 0] = 1.0
    u[20:30, 0] = -1.0
    u[30:, 1] = 1.3 * v0
    return u


def euler_rollout(x0: Sequence[float], controls: np.ndarray) -> np.ndarray:
    """Plain step-by-step Euler rollout of one car, (T, 4) post-step states (a reference)."""
    s = np.array(x0, dtype=float)
    out = np.empty((len(controls), 4))
    for t, (steer, acc) in enumerate(np.asarray(controls, dtype=float)):
        x, y, th, v = s
        s = np.array([x + DT * v * np.cos(th), y + DT * v * np.sin(th), th + DT * v * steer,
                      v + DT * (acc - FRICTION * v)])
        out[t] = s
    return out


def _speed_matrix() -> tuple[np.ndarray, np.ndarray]:
    """``v_k = v0 * decay[k] + accel_blocks @ gain[:, k]`` for k = 0..50 (pre- and post-step)."""
    r = 1.0 - DT * FRICTION
    decay = r ** np.arange(STEPS + 1)
    gain = np.zeros((N_BLOCKS, STEPS + 1))
    for k in range(1, STEPS + 1):
        gain[:, k] = r * gain[:, k - 1]
        gain[(k - 1) // BLOCK_STEPS, k] += DT
    return decay, gain


_DECAY, _GAIN = _speed_matrix()


@dataclass
class Rollout:
    """
    A simulated batch: arrays over (N, 51) time indices 0..50 (index 0 = initial state).

    ``dv`` (dt times the speed at steps 0..49) and the cosine and sine of the heading (N, 51)
    are the rollout's intermediates, kept for the features and the reverse mode.
    """

    x: np.ndarray
    y: np.ndarray
    th: np.ndarray
    v: np.ndarray
    steer: np.ndarray            # (N, 50) steer applied at step k
    dv: np.ndarray
    cos: np.ndarray
    sin: np.ndarray

    def recorded(self) -> np.ndarray:
        """Post-step states t = 1..50 as (N, 50, 4): x, y, heading, speed."""
        return np.stack([self.x[:, 1:], self.y[:, 1:], self.th[:, 1:], self.v[:, 1:]], axis=-1)


_ADD = np.add
_V0_DECAY: dict[float, np.ndarray] = {}


def rollout(controls: np.ndarray, x0: Sequence[float] = ROBOT_X0) -> Rollout:
    """Simulate a batch of validated (N, 10) control vectors in closed form."""
    n = controls.shape[0]
    x0_, y0_, th0, v0 = (float(a) for a in x0)
    v0_decay = _V0_DECAY.get(v0)
    if v0_decay is None:                 # v0 * _DECAY[None, :], computed once per start speed
        v0_decay = v0 * _DECAY[None, :]
        v0_decay.setflags(write=False)
        _V0_DECAY[v0] = v0_decay
    steer = np.repeat(controls[:, 0::2], BLOCK_STEPS, axis=1)          # (N, 50)
    v = v0_decay + _small_matmul(controls[:, 1::2], _GAIN)             # (N, 51)
    dv = DT * v[:, :STEPS]
    th = np.empty((n, STEPS + 1))
    th[:, 0] = th0
    _ADD.accumulate(dv * steer, axis=1, out=th[:, 1:])                 # np.cumsum, unwrapped
    th[:, 1:] += th0
    cos, sin = np.cos(th), np.sin(th)
    x = np.empty_like(th)
    y = np.empty_like(th)
    x[:, 0] = x0_
    y[:, 0] = y0_
    _ADD.accumulate(dv * cos[:, :STEPS], axis=1, out=x[:, 1:])
    _ADD.accumulate(dv * sin[:, :STEPS], axis=1, out=y[:, 1:])
    x[:, 1:] += x0_
    y[:, 1:] += y0_
    return Rollout(x, y, th, v, steer, dv, cos, sin)


def _small_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Multiply ``a @ b``; small batches avoid BLAS (idle BLAS threads spin)."""
    return a @ b if a.shape[0] >= 4096 else np.einsum('ij,jk->ik', a, b)


def _revcumsum(a: np.ndarray) -> np.ndarray:
    """Reverse cumulative sum along time: index k holds the sum over steps ≥ k."""
    return _ADD.accumulate(a[:, ::-1], axis=1)[:, ::-1]


def backprop(ro: Rollout, gx: np.ndarray, gy: np.ndarray, gth: np.ndarray, gv: np.ndarray
             ) -> np.ndarray:
    """
    Gradient w.r.t. the (N, 10) controls, given adjoints of the recorded states t = 1..50.

    With ``C·_k = Σ_{t>k} ḡ·_t`` (reverse cumulative sums), the Euler sums give
    ``θ̂_t = ḡθ_t + dt v_t (−CX_t sin θ_t + CY_t cos θ_t)`` (heading's total adjoint),
    ``v̄_k = ḡv_k + dt (CX_k cos θ_k + CY_k sin θ_k + CΘ̂_k u0_k)`` and
    ``ū0_k = dt v_k CΘ̂_k``; the speed is linear in the accelerations.
    """
    n = gx.shape[0]
    dv = ro.dv                              # dt v_k, as the rollout computed it
    cx = _revcumsum(gx)                     # index k: Σ_{t ≥ k+1} over recorded t
    cy = _revcumsum(gy)
    cos, sin = ro.cos[:, :STEPS], ro.sin[:, :STEPS]
    g_th = dv * (cy * cos - cx * sin)       # through x, y of later steps, at pre-step k
    th_hat = gth.copy()
    th_hat[:, :-1] += g_th[:, 1:]
    cth = _revcumsum(th_hat)
    vbar = np.zeros((n, STEPS + 1))
    vbar[:, 1:] = gv
    vbar[:, :STEPS] += DT * (cx * cos + cy * sin + cth * ro.steer)
    steer_bar = dv * cth
    grad = np.empty((n, N_CONTROLS))
    grad[:, 0::2] = _ADD.reduce(steer_bar.reshape(n, N_BLOCKS, BLOCK_STEPS), axis=2)
    grad[:, 1::2] = _small_matmul(vbar, _GAIN.T)
    return grad


def random_controls(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` control vectors uniform in [−1, 1]^10."""
    return rng.uniform(-1.0, 1.0, size=(n, N_CONTROLS))
