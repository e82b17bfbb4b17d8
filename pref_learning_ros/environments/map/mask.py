"""
The preference mask: the learned cost of every map cell, in the costs Nav2's planner adds.

Under weights ``w`` (zones, then time) driving one metre through a cell of zone ``z`` costs
``rate = w_z + w_time / speed`` (``w_z = 0`` outside every zone). Nav2's keepout filter turns a
mask value ``v`` into the costmap cost ``round(v · 254 / 100)`` and keeps the larger of it and the
cost already there (static and inflation layers); its global planners then charge per metre a
neutral step plus a term that grows with the cell's cost (``PlannerCosts.extra``). So that the
planner trades distance against zones as learned, a cell's cost must make its step dearer than
a cost-0 step by ``rate / rate_min − 1``, ``rate_min`` being the cheapest rate on the map::

    extra(cell) = rate(cell) / rate_min − 1                  0 in the cheapest zone
    cost(cell)  = PlannerCosts.cost_for(extra)     NavFn: 62.5 · extra; Smac 2D: 126 · extra
    mask(cell)  = round(cost / 2.54)                         at most 99 (cost 251), never lethal

The cheapest zone gets mask 0: the keepout filter's max leaves the inflation layer's gradient
there untouched. Each planner can say at most ``PlannerCosts.max_ratio`` (NavFn 5.0, Smac 2D
3.0): when the dearest rate is further above the cheapest, every extra is shrunk by the same
factor so the dearest lands on 99 (the order and the proportions between zones are kept, the
trade-off against distance is then weaker than learned).
Cells the robot centre may not occupy (blocked, or within the robot radius) are -1 (unknown):
the filter leaves them to Nav2's own static and inflation layers. docs/map.md has a worked
example and the limits (turns, the time weight, saturation).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Mapping, Optional

import numpy as np
from pref_learning_ros.environments.map.lattice import MapLattice
from pref_learning_ros.errors import ScenarioError

MASK_MAX = 99                  # mask 99 -> cost 251; 100 would be lethal (254)
COST_PER_MASK = 254 / 100      # Nav2: cost = round(mask · (LETHAL − FREE) / (100 − 0))
NON_OBSTACLE_MAX = 252         # Smac and Theta* normalise costs by it
NAVFN_NEUTRAL, NAVFN_FACTOR = 50.0, 0.8      # NavFn's COST_NEUTRAL and COST_FACTOR constants
PLANNERS = ('navfn', 'smac_2d', 'smac_hybrid', 'smac_lattice', 'theta_star')


@dataclass(frozen=True)
class PlannerCosts:
    """
    The user's global planner and its cost settings (defaults: Nav2's).

    ``extra(cost)`` is how much dearer, per metre, that planner finds a cell of ``cost`` than
    a cell of cost 0:

    - ``navfn``: step ``COST_NEUTRAL + COST_FACTOR · cost`` = 50 + 0.8 · cost -> 0.016 · cost;
    - ``smac_2d``: step length · (1 + cost_travel_multiplier · cost / 252);
    - ``smac_hybrid`` / ``smac_lattice``: length · ((1 − retrospective_penalty)
      + cost_penalty · cost / 252) (turn and reverse penalties multiply it);
    - ``theta_star``: w_euc_cost · length + w_traversal_cost · (cost / 252)² · length.
    """

    planner: str = 'navfn'
    cost_travel_multiplier: float = 2.0
    cost_penalty: float = 2.0
    retrospective_penalty: float = 0.015
    w_euc_cost: float = 1.0
    w_traversal_cost: float = 2.0

    def extra(self, cost: Any) -> np.ndarray:
        """Return the planner's extra cost per metre of cells of ``cost``, over a cost-0 cell."""
        c = np.asarray(cost, dtype=float)
        if self.planner == 'navfn':
            return NAVFN_FACTOR * c / NAVFN_NEUTRAL
        if self.planner == 'smac_2d':
            return self.cost_travel_multiplier * c / NON_OBSTACLE_MAX
        if self.planner in ('smac_hybrid', 'smac_lattice'):
            return self.cost_penalty * c / NON_OBSTACLE_MAX / (1.0 - self.retrospective_penalty)
        return self.w_traversal_cost / self.w_euc_cost * (c / NON_OBSTACLE_MAX) ** 2

    def cost_for(self, extra: Any) -> np.ndarray:
        """Return the costmap cost whose ``extra`` is ``extra`` (inverse of ``extra``)."""
        e = np.maximum(np.asarray(extra, dtype=float), 0.0)
        if self.planner == 'theta_star':
            return NON_OBSTACLE_MAX * np.sqrt(e * self.w_euc_cost / self.w_traversal_cost)
        return e / float(self.extra(1.0))

    @property
    def max_ratio(self) -> float:
        """Return the dearest rate, relative to the cheapest, that the mask can express."""
        return 1.0 + float(self.extra(round(MASK_MAX * COST_PER_MASK)))


def mask_costs_from(cfg: Optional[Mapping[str, Any]], where: str) -> PlannerCosts:
    """Parse a scenario's ``preference_mask: {planner, <its cost settings>}``."""
    if cfg is None:
        return PlannerCosts()
    known = tuple(f.name for f in fields(PlannerCosts))
    if not isinstance(cfg, Mapping) or sorted(set(cfg) - set(known)):
        raise ScenarioError(f'{where}: preference_mask takes {known}, got {cfg!r}')
    if cfg.get('planner', 'navfn') not in PLANNERS:
        raise ScenarioError(f'{where}: preference_mask.planner must be one of {PLANNERS}, got '
                            f'{cfg.get("planner")!r}')
    vals = {}
    for key in known[1:]:
        if key in cfg:
            try:
                vals[key] = float(cfg[key])
            except (TypeError, ValueError):
                raise ScenarioError(f'{where}: preference_mask.{key} must be a number') from None
            if not np.isfinite(vals[key]) or vals[key] <= 0 and key != 'retrospective_penalty':
                raise ScenarioError(f'{where}: preference_mask.{key} must be > 0')
    if not 0 <= vals.get('retrospective_penalty', 0.015) < 1:
        raise ScenarioError(f'{where}: preference_mask.retrospective_penalty must be in [0, 1)')
    return PlannerCosts(str(cfg.get('planner', 'navfn')), **vals)


def cost_rates(lattice: MapLattice, weights: np.ndarray) -> np.ndarray:
    """Return the learned cost per metre of every map cell, ``[y, x]`` (NaN where unsafe)."""
    w = np.asarray(weights, dtype=float)
    if w.shape != (lattice.dim,):
        raise ValueError(f'weights must have {lattice.dim} entries, got shape {w.shape}')
    zone_w = np.concatenate([w[:-1], [0.0]])           # index -1 (no zone) reads the 0
    rate = zone_w[lattice.zone_of] + w[-1] / lattice.speed
    return np.where(lattice.unsafe, np.nan, rate)


def preference_mask(lattice: MapLattice, weights: np.ndarray,
                    costs: Optional[PlannerCosts] = None) -> tuple[np.ndarray, float]:
    """Return ``(mask[y, x] int8 in -1, 0..99, rate_min)`` for weights (see module docstring)."""
    costs = costs or PlannerCosts()
    rate = cost_rates(lattice, weights)
    safe = np.isfinite(rate)
    if not np.any(safe):
        raise ValueError('no map cell is safe for the robot: the mask would be empty')
    if np.nanmin(rate) <= 0:
        raise ValueError('the weights give a non-positive cost per metre somewhere: they lie '
                         'outside the weight space')
    low = float(np.nanmin(rate))
    extra = np.where(safe, rate, low) / low - 1.0
    top, most = float(extra.max()), costs.max_ratio - 1.0
    if top > most:                     # too strong for the planner: shrink every extra alike
        extra = extra * (most / top)
    cost = costs.cost_for(extra)
    scaled = np.clip(np.rint(cost / COST_PER_MASK), 0, MASK_MAX)
    return np.where(safe, scaled, -1).astype(np.int8), low


def filter_cost(mask: np.ndarray) -> np.ndarray:
    """Return the cost Nav2's keepout filter reads from mask values (-1 -> 255, no information)."""
    m = np.asarray(mask, dtype=float)
    return np.where(m < 0, 255, np.rint(m * COST_PER_MASK)).astype(np.int64)


def rates_from_mask(mask: np.ndarray, rate_min: float,
                    costs: Optional[PlannerCosts] = None) -> np.ndarray:
    """Read a mask back into cost per metre as the planner sees it (NaN at -1)."""
    costs = costs or PlannerCosts()
    m = np.asarray(mask)
    return np.where(m < 0, np.nan, rate_min * (1.0 + costs.extra(filter_cost(m))))


def saturated_share(lattice: MapLattice, weights: np.ndarray,
                    costs: Optional[PlannerCosts] = None) -> float:
    """Return the share of safe cells whose rate is beyond the planner's range (shrunk)."""
    costs = costs or PlannerCosts()
    rate = cost_rates(lattice, weights)
    safe = np.isfinite(rate)
    ratio = rate[safe] / np.min(rate[safe])
    return float(np.mean(ratio > costs.max_ratio * (1 + 1e-9)))
