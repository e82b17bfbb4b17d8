"""
Reference versions of how Nav2 composes a global costmap and how its planners use it.

Written from Nav2's documentation and sources (facts, not code), small enough to read:

- static layer: occupied -> 254 (lethal), unknown -> lethal here (no unknown on these maps);
- inflation layer: 253 within the inscribed radius of a lethal cell, then
  ``252 · exp(−cost_scaling_factor · (d − inscribed))`` up to ``inflation_radius``, 0 beyond;
- the keepout filter: mask ``v`` -> ``round(v · 254 / 100)``, -1 skipped, the larger cost kept;
- planners on 8-connected cells (a step enters the next cell; cells of cost >= 253 are not
  entered), each with its own step cost: NavFn ``(50 + 0.8 c) · len``, Smac 2D
  ``len · (1 + cost_travel_multiplier · c / 252)``, Theta* ``len · (w_euc_cost +
  w_traversal_cost · (c / 252)²)`` (Theta*'s any-angle shortcuts are left out: its cost
  function on the 8-connected grid).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from pref_learning_ros.environments.map.mask import filter_cost
from scipy.ndimage import distance_transform_edt
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

LETHAL, INSCRIBED = 254, 253


@dataclass(frozen=True)
class Inflation:
    """The user's inflation layer: robot (inscribed) radius, inflation radius and decay."""

    inscribed_radius: float = 0.25
    inflation_radius: float = 0.55
    cost_scaling_factor: float = 3.0


def clearance(blocked: np.ndarray, resolution: float) -> np.ndarray:
    """Return metres from every cell centre to the nearest blocked cell centre."""
    return distance_transform_edt(~blocked) * resolution


def base_costmap(blocked: np.ndarray, resolution: float, inflation: Inflation) -> np.ndarray:
    """Return the static + inflation layers' costs (0..254) of a map."""
    d = clearance(blocked, resolution)
    decay = np.rint(252.0 * np.exp(-inflation.cost_scaling_factor
                                   * (d - inflation.inscribed_radius)))
    cost = np.where(d <= inflation.inflation_radius, decay, 0.0)
    cost = np.where(d <= inflation.inscribed_radius, INSCRIBED, cost)
    return np.where(blocked, LETHAL, cost).astype(np.int64)


def with_keepout(costmap: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Apply the keepout filter: the larger of the costmap's cost and the mask's, -1 skipped."""
    fc = filter_cost(mask)
    return np.where((mask >= 0) & (fc > costmap), fc, costmap)


def step_factor(planner: str, cost: np.ndarray, **settings: float) -> np.ndarray:
    """Return each planner's cost per unit of step length of entering cells of ``cost``."""
    c = np.asarray(cost, dtype=float)
    if planner == 'navfn':
        return 50.0 + 0.8 * c
    if planner == 'smac_2d':
        return 1.0 + settings.get('cost_travel_multiplier', 2.0) * c / 252.0
    if planner == 'theta_star':
        return (settings.get('w_euc_cost', 1.0)
                + settings.get('w_traversal_cost', 2.0) * (c / 252.0) ** 2)
    raise ValueError(f'no reference planner {planner!r}')


def plan_cells(costmap: np.ndarray, start: tuple[int, int], goal: tuple[int, int],
               planner: str, **settings: float) -> np.ndarray:
    """Return the cheapest 8-connected cell path ``[(x, y), ...]`` under a planner's step cost."""
    h, w = costmap.shape
    ok = costmap < INSCRIBED
    for name, (x, y) in (('start', start), ('goal', goal)):
        if not ok[y, x]:
            raise ValueError(f'{name} cell {(x, y)} has cost {costmap[y, x]}')
    factor = step_factor(planner, costmap, **settings).ravel()
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, vals = [], [], []
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)):
        src = idx[max(0, -dy):h - max(0, dy), max(0, -dx):w - max(0, dx)]
        dst = idx[max(0, dy):h - max(0, -dy), max(0, dx):w - max(0, -dx)]
        keep = ok.ravel()[src.ravel()] & ok.ravel()[dst.ravel()]
        s, d = src.ravel()[keep], dst.ravel()[keep]
        rows.append(s)
        cols.append(d)
        vals.append(math.hypot(dx, dy) * factor[d])
    graph = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(h * w, h * w)).tocsr()
    s0, g0 = start[1] * w + start[0], goal[1] * w + goal[0]
    dist, pred = dijkstra(graph, indices=s0, return_predecessors=True)
    if not np.isfinite(dist[g0]):
        raise ValueError('no path between start and goal on the costmap')
    out = [g0]
    while out[-1] != s0:
        out.append(int(pred[out[-1]]))
    cells = np.array(out[::-1])
    return np.column_stack([cells % w, cells // w])


def learned_cost(cells: np.ndarray, rate: np.ndarray, resolution: float) -> float:
    """Return the learned driving cost of a cell path: each step's metres at both cells' rates."""
    step = resolution * np.hypot(*np.diff(cells, axis=0).T)
    r = rate[cells[:, 1], cells[:, 0]]
    return float(np.sum(step * 0.5 * (r[:-1] + r[1:])))


def absolute_mask(rate: np.ndarray, safe: np.ndarray) -> np.ndarray:
    """Return the previous encoding, ``clip(round(99 · rate / rate_max), 1, 99)``."""
    top = float(np.max(rate[safe]))
    return np.where(safe, np.clip(np.rint(99 * rate / top), 1, 99), -1).astype(np.int64)
