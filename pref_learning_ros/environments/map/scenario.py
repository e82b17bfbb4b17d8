"""
Map scenarios (``environment: map``): a Nav2 map file, zones, a robot, start-goal poses.

The schema is documented in ``docs/map.md``. File paths (``map``, ``zones.mask``) are relative
to the scenario file. Every problem is reported as a ``ScenarioError`` naming the file and key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from typing import Optional

import numpy as np
from pref_learning_ros.core.model import Sense, WeightSpace
from pref_learning_ros.environments.base import Scenario
from pref_learning_ros.environments.map.lattice import MapLattice
from pref_learning_ros.environments.map.mapfile import GridMap, OCCUPIED
from pref_learning_ros.environments.map.mask import PlannerCosts
from pref_learning_ros.environments.map.planner import MapPlanner
from pref_learning_ros.environments.map.zones import ZoneSpec
from pref_learning_ros.errors import ScenarioError

PLAN_THREADS = min(2, os.cpu_count() or 1)     # threads planning Ω of a pair (nogil search)


@dataclass(frozen=True)
class Robot:
    """The robot and lattice settings of a map scenario (``planning:`` in the file)."""

    planning_resolution: float = 0.25
    robot_radius: float = 0.3
    headings: int = 8
    speed: float = 0.5
    rotation_time: float = 4.0
    path_spacing: float = 0.05


@dataclass(frozen=True)
class PoseGoal:
    """A start pose ``(x, y, yaw)`` and a goal position ``(x, y)``, map-frame metres."""

    start: tuple[float, float, float]
    goal: tuple[float, float]


@dataclass
class MapScenario(Scenario):
    """A checked map scenario: map, zones, lattice, start-goal poses and learning settings."""

    ENVIRONMENT = 'map'

    name: str
    sense: Sense
    grid: GridMap
    zone_of: np.ndarray
    zone_names: tuple[str, ...]
    robot: Robot
    map_lattice: MapLattice
    start_goal_pairs: tuple[PoseGoal, ...]
    weight_space: WeightSpace
    bank_size: int = 200
    p: float = 0.85
    description: str = ''
    source: str = '<dict>'
    zone_table: Optional[ZoneSpec] = None   # the zone sources, to draw them on a live map
    zone_labels: tuple[str, ...] = ()       # display names (``label:``), else the zone names
    extra_obstacles: Optional[np.ndarray] = None     # keepout mask cells made obstacles
    mask_costs: PlannerCosts = field(default_factory=PlannerCosts)
    _planners: dict = field(default_factory=dict, repr=False)

    @property
    def labels(self) -> tuple[str, ...]:
        """Display names of the zones (their names where no ``label:`` was given)."""
        return self.zone_labels or self.zone_names

    def display_names(self) -> dict[str, str]:
        """Return ``{zone name: label}`` for the zones given a ``label:``."""
        return {n: lab for n, lab in zip(self.zone_names, self.labels) if lab != n}

    @property
    def feature_names(self) -> tuple[str, ...]:
        return self.map_lattice.feature_names

    def planner(self, pair: int = 0) -> MapPlanner:
        """Return the exact planner for start-goal pair ``pair`` (built once, then cached)."""
        if not 0 <= pair < len(self.start_goal_pairs):
            raise ScenarioError(f'{self.name}: start-goal pair {pair} does not exist '
                                f'(it has {len(self.start_goal_pairs)})')
        if pair not in self._planners:
            sg = self.start_goal_pairs[pair]
            self._planners[pair] = self.planner_for(sg.start, sg.goal)
        return self._planners[pair]

    def planner_for(self, start: tuple[float, float, float], goal: tuple[float, float]
                    ) -> MapPlanner:
        """Return a planner between any start pose and goal (``ValueError`` with a reason)."""
        return MapPlanner(self.map_lattice, start, goal, self.robot.path_spacing,
                          jobs=PLAN_THREADS)

    def with_grid(self, grid: GridMap, zone_of: Optional[np.ndarray] = None,
                  live_mask: Optional[GridMap] = None) -> 'MapScenario':
        """
        Return this scenario on another map (a live ``map`` topic); ``ValueError`` with a reason.

        The zones stay as they are on a map of the same geometry; on another geometry polygons
        are drawn again on it, and mask zones need ``live_mask`` (the live ``zone_mask``).
        """
        obstacles = self.extra_obstacles
        if zone_of is None and (live_mask is not None
                                or grid.values.shape != self.zone_of.shape):
            if self.zone_table is None:
                raise ValueError(f'the map ({grid.width}x{grid.height}) does not have the '
                                 "geometry of the scenario's zones; serve a zone mask on "
                                 'zone_mask')
            try:
                z = self.zone_table.build(grid, live_mask)
            except ScenarioError as exc:
                raise ValueError(str(exc)) from None
            if z.names != self.zone_names:
                raise ValueError(f'the zones on the new map are {z.names}, the scenario has '
                                 f'{self.zone_names}')
            zone_of, obstacles = z.zone_of, z.obstacles
        zones = self.zone_of if zone_of is None else zone_of
        if zones.shape != grid.values.shape:
            raise ValueError(f'the zones cover {zones.shape[1]}x{zones.shape[0]} cells, the new '
                             f'map {grid.width}x{grid.height}')
        if obstacles is not None and obstacles.shape == grid.values.shape and obstacles.any():
            grid = GridMap(np.where(obstacles, OCCUPIED, grid.values).astype(np.int8),
                           grid.resolution, grid.origin)
        lat = build_lattice(grid, zones, self.zone_names, self.robot)
        return MapScenario(self.name, self.sense, grid, zones, self.zone_names, self.robot, lat,
                           self.start_goal_pairs, self.weight_space, self.bank_size, self.p,
                           self.description, self.source, self.zone_table, self.zone_labels,
                           obstacles, self.mask_costs)

    def describe(self) -> str:
        """Map size, lattice size, zones, and distinct optimal paths per start-goal pair."""
        g, lat, r = self.grid, self.map_lattice, self.robot
        lines = [f'{self.name}: map {g.width}x{g.height} cells of {g.resolution:g} m '
                 f'({g.width * g.resolution:.1f} x {g.height * g.resolution:.1f} m), '
                 f'{int((~g.blocked).sum())} free',
                 f'  lattice {lat.nx}x{lat.ny} nodes of {lat.step:g} m x {lat.headings} '
                 f'headings: {int(lat.node_free.sum())} free nodes, {lat.n_states} states, '
                 f'{lat.n_edges} edges; robot radius {r.robot_radius:g} m',
                 f'  zones ({len(self.zone_names)}): ' + ', '.join(
                     f'{n}{_label(n, lab)} {int(((self.zone_of == k) & ~g.blocked).sum())} '
                     'free cells'
                     for k, (n, lab) in enumerate(zip(self.zone_names, self.labels))),
                 f'  d = {self.dim}, weights: {self.weight_space.kind}, '
                 f'|Omega| = {self.bank_size} per run']
        w = self.weight_space.sample(np.random.default_rng(0), self.bank_size)
        for k in range(len(self.start_goal_pairs)):
            feats = np.array([p.features for p in self.planner(k).optimal_paths(w)])
            n = np.unique(feats.round(9), axis=0).shape[0]
            lines.append(f'  start-goal pair {k}: {n} distinct optimal paths for '
                         f'{self.bank_size} weights')
        return '\n'.join(lines)


def _label(name: str, label: str) -> str:
    return '' if label == name else f' ({label!r})'


def build_lattice(grid: GridMap, zone_of: np.ndarray, names: tuple[str, ...], robot: Robot
                  ) -> MapLattice:
    """Build the lattice of a map for a robot (``ValueError`` on impossible settings)."""
    return MapLattice(grid, zone_of, names, robot.planning_resolution, robot.robot_radius,
                      robot.headings, robot.speed, robot.rotation_time)
