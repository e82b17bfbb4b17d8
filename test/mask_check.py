"""
The preference mask through Nav2's cost composition, against ``preferred_plan``: maps and cases.

``check_case`` composes the costs as Nav2 does (``nav2_reference``), plans on them with a
reference planner, and compares the path's learned driving cost with ``preferred_plan``'s (the
lattice's optimum; turns in place left out of both, the mask cannot price them). It also plans
on the previous absolute-rate encoding, for comparison. Used by ``test_map_mask_nav2.py`` (small
cases) and ``scripts/mask_cost_check.py`` (the full distribution in docs/map.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from map_helpers import write_map
from nav2_reference import (absolute_mask, base_costmap, clearance, Inflation, learned_cost,
                            plan_cells, with_keepout)
import numpy as np
from pref_learning_ros.environments.map.lattice import MapLattice
from pref_learning_ros.environments.map.mapfile import load_map_yaml
from pref_learning_ros.environments.map.mask import (PlannerCosts, preference_mask,
                                                     saturated_share)
from pref_learning_ros.environments.map.planner import MapPlanner
from pref_learning_ros.environments.map.zones import zones_from_polygons

ROOT = Path(__file__).resolve().parents[1]


@dataclass
class MapCase:
    """A map with zones, its lattice, start-goal pairs (map metres) and the user's inflation."""

    name: str
    lattice: MapLattice
    pairs: list
    inflation: Inflation
    _turn_free: Optional[MapLattice] = None

    @property
    def turn_free(self) -> MapLattice:
        """Return the same lattice with turns in place free: what a mask can price."""
        if self._turn_free is None:
            lat = self.lattice
            self._turn_free = MapLattice(lat.grid, lat.zone_of, lat.feature_names[:-1],
                                         lat.step, lat.robot_radius, lat.headings, lat.speed,
                                         rotation_time=1e-3)   # turns all but free
        return self._turn_free


def aisles_map(folder: Path, racks: int = 4, aisle: float = 2.4, depth: float = 1.0,
               length: float = 6.0, res: float = 0.05) -> MapCase:
    """Return a warehouse with real-size aisles: ``racks`` rows of racks, cross aisles at ends."""
    width = racks * depth + (racks + 1) * aisle
    height = length + 2 * 2.5
    w, h = int(round(width / res)), int(round(height / res))
    img = np.full((h, w), 254, np.uint8)
    img[:2, :] = img[-2:, :] = 0
    img[:, :2] = img[:, -2:] = 0
    xs = [aisle + k * (aisle + depth) for k in range(racks)]
    for x in xs:                                   # racks from y = 2.5 to 2.5 + length
        c0, c1 = int(round(x / res)), int(round((x + depth) / res))
        img[h - int(round((2.5 + length) / res)):h - int(round(2.5 / res)), c0:c1] = 0
    grid = load_map_yaml(write_map(folder, 'aisles', img, resolution=res))
    polys = [{'name': 'south_cross', 'points': [[0, 0], [width, 0], [width, 2.5], [0, 2.5]]},
             {'name': 'north_cross', 'points': [[0, height - 2.5], [width, height - 2.5],
                                                [width, height], [0, height]]}]
    for k in range(racks + 1):                     # aisles alternate between two names
        x0 = 0.0 if k == 0 else xs[k - 1] + depth
        polys.append({'name': f'aisle_{k % 2}',
                      'points': [[x0, 2.5], [x0 + aisle, 2.5], [x0 + aisle, 2.5 + length],
                                 [x0, 2.5 + length]]})
    zone_of, names = zones_from_polygons(grid, polys, 'aisles')
    lat = MapLattice(grid, zone_of, names, 0.25, 0.3, 8, speed=0.5, rotation_time=2.0)
    pairs = [((aisle / 2, 1.2, 0.0), (width - aisle / 2, height - 1.2)),
             ((width / 2, 1.2, 0.0), (aisle / 2, height - 1.2))]
    return MapCase('aisles', lat, pairs, Inflation(0.3, 0.8, 3.0))


def facility_map() -> MapCase:
    """Return the bundled 20 x 12 m facility (six zones) with its two start-goal pairs."""
    from pref_learning_ros.environments.loading import load_scenario
    scen = load_scenario(ROOT / 'config' / 'scenarios' / 'facility.yaml')
    pairs = [(sg.start, sg.goal) for sg in scen.start_goal_pairs]
    return MapCase('facility', scen.map_lattice, pairs, Inflation(0.25, 0.55, 3.0))


def scenario_map(path: Path, name: str, inflation: Inflation) -> MapCase:
    """Return any map scenario file as a case."""
    from pref_learning_ros.environments.loading import load_scenario
    scen = load_scenario(path)
    return MapCase(name, scen.map_lattice, [(sg.start, sg.goal) for sg in scen.start_goal_pairs],
                   inflation)


@dataclass
class Result:
    """One case: the reference path's learned cost relative to ``preferred_plan``, and more."""

    rel: float                  # reference path cost / preferred_plan cost - 1 (mask)
    rel_free: float             # the same against the lattice's optimum with turns free
    rel_old: float              # the same with the previous absolute-rate encoding
    rel_old_free: float         # the previous encoding against the turn-free optimum
    saturated: float            # share of safe cells whose rate the mask caps
    clear_new: float            # min clearance (m) of the path over cells where the mask is 0
    clear_none: float           # min clearance of the path planned with no mask at all
    clear_old: float            # min clearance of the old encoding's path
    same_as_base: bool          # the composed costmap equals the no-mask one on mask-0 cells


def _cell(lat: MapLattice, xy) -> tuple[int, int]:
    mx, my = lat.grid.world_to_cell(xy[0], xy[1])
    return int(mx), int(my)


def _driving_cost(path, w: np.ndarray, speed: float) -> float:
    """Return a lattice path's learned cost without its turns in place (masks cannot say them)."""
    length = float(np.sum(np.hypot(*np.diff(path.poses[:, :2], axis=0).T)))
    return float(path.features[:-1] @ w[:-1] + length / speed * w[-1])


def check_case(case: MapCase, pair: int, w: np.ndarray, planner: str,
               base: Optional[np.ndarray] = None, plain: Optional[np.ndarray] = None) -> Result:
    """Run one (map, pair, weights, planner) case; ``base``/``plain`` may be passed in cached."""
    lat, (start, goal) = case.lattice, case.pairs[pair]
    g = lat.grid
    res = g.resolution
    pref_cost = _driving_cost(MapPlanner(lat, start, goal).optimal_path(w), w, lat.speed)
    free_cost = _driving_cost(MapPlanner(case.turn_free, start, goal).optimal_path(w), w,
                              lat.speed)
    zone_w = np.concatenate([w[:-1], [0.0]])
    rate = zone_w[lat.zone_of] + w[-1] / lat.speed
    if base is None:
        base = base_costmap(g.blocked, res, case.inflation)
    s, t = _cell(lat, start), _cell(lat, goal)
    if plain is None:
        plain = plan_cells(base, s, t, planner)
    costs = PlannerCosts(planner)
    mask, _ = preference_mask(lat, w, costs)
    composed = with_keepout(base, mask)
    cells = plan_cells(composed, s, t, planner)
    old = plan_cells(with_keepout(base, absolute_mask(rate, ~lat.unsafe)), s, t, planner)
    d = clearance(g.blocked, res)
    zero = mask[cells[:, 1], cells[:, 0]] == 0
    clear_new = float(d[cells[zero, 1], cells[zero, 0]].min()) if zero.any() else np.inf
    ref_cost, old_cost = learned_cost(cells, rate, res), learned_cost(old, rate, res)
    return Result(ref_cost / pref_cost - 1, ref_cost / free_cost - 1,
                  old_cost / pref_cost - 1, old_cost / free_cost - 1,
                  saturated_share(lat, w, costs), clear_new,
                  float(d[plain[:, 1], plain[:, 0]].min()),
                  float(d[old[:, 1], old[:, 0]].min()),
                  bool(np.array_equal(composed[mask == 0], base[mask == 0])))


def summary(values: list[float]) -> str:
    """Return 'median, p90, max, share within 5 %' of relative costs (signed; + is dearer)."""
    v = np.asarray(values)
    return (f'median {np.median(v):+.2%}, p90 {np.percentile(v, 90):+.2%}, max {v.max():+.2%}, '
            f'min {v.min():+.2%}, within 5 %: {np.mean(np.abs(v) <= 0.05):.0%}, '
            f'at most 5 % dearer: {np.mean(v <= 0.05):.0%} (n = {v.size})')
