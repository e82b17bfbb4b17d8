"""
Lattice scenarios (``environment: lattice``): a grid facility with marked areas, checked.

The schema is documented in ``docs/scenarios.md``. Every problem is reported as a
``ScenarioError`` naming the file and the offending key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from pref_learning_ros.core.model import Sense, WeightSpace
from pref_learning_ros.environments.base import Scenario
from pref_learning_ros.environments.lattice.planner import Area, HEADINGS, Lattice, LatticePlanner
from pref_learning_ros.errors import ScenarioError


@dataclass(frozen=True)
class StartGoal:
    start: tuple[int, int, int]
    goal: tuple[int, int]


@dataclass
class LatticeScenario(Scenario):
    """A checked lattice scenario: the lattice, its start-goal pairs and the learning settings."""

    ENVIRONMENT = 'lattice'

    name: str
    sense: Sense
    lattice: Lattice
    start_goal_pairs: tuple[StartGoal, ...]
    weight_space: WeightSpace
    bank_size: int = 200
    p: float = 0.85
    description: str = ''
    source: str = '<dict>'
    area_labels: dict = field(default_factory=dict)     # area name -> its ``label:``
    _planners: dict = field(default_factory=dict, repr=False)

    @property
    def feature_names(self) -> tuple[str, ...]:
        return self.lattice.feature_names

    def display_names(self) -> dict[str, str]:
        """Return ``{area name: label}`` for the areas given a ``label:``."""
        return dict(self.area_labels)

    def describe(self) -> str:
        """Return the lattice's size and the distinct optimal paths of each start-goal pair."""
        lat = self.lattice
        lines = [f'{self.name}: {lat.width}x{lat.height} cells of {lat.cell_size:g} m, '
                 f'{lat.cells.shape[0]} free, {lat.n_states} states, {lat.n_edges} edges, '
                 f'{len(lat.areas)} areas, d = {self.dim}, weights: {self.weight_space.kind}']
        w = self.weight_space.sample(np.random.default_rng(0), self.bank_size)
        for k in range(len(self.start_goal_pairs)):
            feats = np.array([p.features for p in self.planner(k).optimal_paths(w)])
            n = np.unique(feats.round(9), axis=0).shape[0]
            lines.append(f'  start-goal pair {k}: {n} distinct optimal paths for '
                         f'{self.bank_size} weights')
        return '\n'.join(lines)

    def planner(self, pair: int = 0) -> LatticePlanner:
        """Return the exact planner for start-goal pair ``pair`` (built once, then cached)."""
        if not 0 <= pair < len(self.start_goal_pairs):
            raise ScenarioError(f'{self.name}: start-goal pair {pair} does not exist '
                                f'(it has {len(self.start_goal_pairs)})')
        if pair not in self._planners:
            sg = self.start_goal_pairs[pair]
            self._planners[pair] = LatticePlanner(self.lattice, sg.start, sg.goal)
        return self._planners[pair]


def _need(d: Mapping[str, Any], key: str, where: str) -> Any:
    if not isinstance(d, Mapping):
        raise ScenarioError(f'{where}: expected a mapping')
    if key not in d:
        raise ScenarioError(f'{where}: missing key {key!r}')
    return d[key]


def _ints(value: Any, n: int, where: str) -> list[int]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ScenarioError(f'{where}: expected a list of {n} integers, got {value!r}')
    try:
        out = [int(v) for v in value]
    except (TypeError, ValueError):
        raise ScenarioError(f'{where}: expected integers, got {value!r}') from None
    if any(float(v) != o for v, o in zip(value, out)):
        raise ScenarioError(f'{where}: expected integers, got {value!r}')
    return out


def _positive(value: Any, where: str, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ScenarioError(f'{where}: expected a number, got {value!r}') from None
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ScenarioError(f"{where}: must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return v


def _occupancy(grid: Mapping[str, Any], src: str) -> np.ndarray:
    if 'occupancy' in grid:
        rows = grid['occupancy']
        if not isinstance(rows, list) or not rows or not all(isinstance(r, str) for r in rows):
            raise ScenarioError(f'{src}: grid.occupancy must be a list of strings')
        width = len(rows[0])
        if any(len(r) != width for r in rows):
            raise ScenarioError(f'{src}: grid.occupancy rows must all have the same length')
        bad = set(''.join(rows)) - set('.#')
        if bad:
            raise ScenarioError(f"{src}: grid.occupancy may hold only '.' and '#', found "
                                f'{sorted(bad)}')
        # written as a picture: the first string is the top row (largest y)
        occ = np.array([[c == '#' for c in r] for r in rows[::-1]], dtype=bool)
        for key in ('width', 'height'):
            if key in grid and int(grid[key]) != occ.shape[1 if key == 'width' else 0]:
                raise ScenarioError(f'{src}: grid.{key} disagrees with grid.occupancy')
        return occ
    width = _ints([_need(grid, 'width', f'{src}: grid')], 1, f'{src}: grid.width')[0]
    height = _ints([_need(grid, 'height', f'{src}: grid')], 1, f'{src}: grid.height')[0]
    if width < 1 or height < 1:
        raise ScenarioError(f'{src}: grid width and height must be >= 1')
    occ = np.zeros((height, width), dtype=bool)
    for k, rect in enumerate(grid.get('obstacles', []) or []):
        x0, x1, y0, y1 = _ints(rect, 4, f'{src}: grid.obstacles[{k}]')
        if not (0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height):
            raise ScenarioError(f'{src}: grid.obstacles[{k}] {rect} lies outside the '
                                f'{width}x{height} grid')
        occ[y0:y1, x0:x1] = True
    return occ


def _heading(value: Any, where: str) -> int:
    if isinstance(value, str) and value.strip().upper() in HEADINGS:
        return HEADINGS.index(value.strip().upper())
    if isinstance(value, int) and 0 <= value < 4:
        return value
    raise ScenarioError(f'{where}: heading must be one of {HEADINGS} (or 0-3), got {value!r}')


def _lattice(data: Mapping[str, Any], src: str) -> Lattice:
    """Check the ``grid:``, ``areas:`` and ``lattice:`` sections and build the state lattice."""
    grid = _need(data, 'grid', src)
    occ = _occupancy(grid, src)
    cell = _positive(_need(grid, 'cell_size', f'{src}: grid'), f'{src}: grid.cell_size')
    origin = grid.get('origin', [0.0, 0.0])
    if not isinstance(origin, (list, tuple)) or len(origin) != 2:
        raise ScenarioError(f'{src}: grid.origin must be [x, y]')

    items = _area_items(_need(data, 'areas', src), src)
    areas = [Area(str(n), *_ints(r, 4, f'{src}: areas.{n}')) for n, r, _ in items]

    lat_cfg = data.get('lattice', {}) or {}
    if int(lat_cfg.get('headings', 4)) != 4:
        raise ScenarioError(f'{src}: lattice.headings: only 4 headings are supported')
    speed = _positive(lat_cfg.get('speed', 1.0), f'{src}: lattice.speed')
    t_rot = _positive(lat_cfg.get('rotation_time', 20.0), f'{src}: lattice.rotation_time',
                      allow_zero=True)
    try:
        return Lattice(occ, cell, areas, speed, t_rot,
                       origin=(float(origin[0]), float(origin[1])))
    except ValueError as exc:
        raise ScenarioError(f'{src}: {exc}') from None


def _area_items(raw: Any, src: str) -> list[tuple[str, Any, str]]:
    """
    Return ``(name, cells, label)`` of each area of ``areas:``, a mapping or a list.

    An area is ``name: [x0, x1, y0, y1]``, or ``name: {cells: [...], label: 'top aisle'}``
    (the label is the zone's display name for a person; default: none), or in a list
    ``{name: ..., cells: [...], label: ...}``.
    """
    if isinstance(raw, Mapping):
        pairs = [(str(n), v) for n, v in raw.items()]
    elif isinstance(raw, list):
        pairs = [(str(_need(a, 'name', f'{src}: areas[{k}]')), a) for k, a in enumerate(raw)]
    else:
        raise ScenarioError(f'{src}: areas must be a mapping of name to [x0, x1, y0, y1]')
    out = []
    for name, value in pairs:
        where = f'{src}: areas.{name}'
        if not isinstance(value, Mapping):
            out.append((name, value, ''))
            continue
        unknown = sorted(set(value) - {'name', 'cells', 'label'})
        if unknown:
            raise ScenarioError(f'{where}: unknown keys {unknown} (an area has cells and label)')
        label = value.get('label', '')
        if not isinstance(label, str) or len(label) > 60 or (label and not label.strip()):
            raise ScenarioError(f'{where}.label: expected a short text (at most 60 '
                                f'characters), got {label!r}')
        out.append((name, _need(value, 'cells', where), label.strip()))
    return out


def _start_goal_pairs(data: Mapping[str, Any], src: str) -> list[StartGoal]:
    """Check ``start_goal_pairs:``: each a start ``[x, y, heading]`` and a goal cell ``[x, y]``."""
    pairs_raw = _need(data, 'start_goal_pairs', src)
    if not isinstance(pairs_raw, list) or not pairs_raw:
        raise ScenarioError(f'{src}: start_goal_pairs must be a non-empty list')
    pairs = []
    for k, pr in enumerate(pairs_raw):
        where = f'{src}: start_goal_pairs[{k}]'
        st = _need(pr, 'start', where)
        if not isinstance(st, (list, tuple)) or len(st) != 3:
            raise ScenarioError(f'{where}.start must be [x, y, heading]')
        sx, sy = _ints(st[:2], 2, f'{where}.start')
        gx, gy = _ints(_need(pr, 'goal', where), 2, f'{where}.goal')
        pairs.append(StartGoal((sx, sy, _heading(st[2], f'{where}.start')), (gx, gy)))
    return pairs


def _admissible_cone(dim: int, eta: float, speed: float) -> np.ndarray:
    """
    Return the rows ``g`` of the admissible cone ``g w >= 0`` of a lattice's weights.

    The cone is ``w_time > 0`` and ``w_i >= -(1 - eta) w_time / v`` for every area i: every
    forward move then costs at least ``eta w_time s_c / v > 0`` and every rotation
    ``w_time t_rot > 0``, so Dijkstra is valid and the optimal cost is positive, while areas
    may still be desired (``w_i < 0``).
    """
    g = np.zeros((dim, dim))
    g[0, -1] = 1.0                                 # w_time > 0
    for i in range(dim - 1):                       # w_i >= -(1 - eta) w_time / v
        g[i + 1, i] = 1.0
        g[i + 1, -1] = (1.0 - eta) / speed
    return g


def _weight_space(data: Mapping[str, Any], lattice: Lattice, src: str) -> WeightSpace:
    """Check the ``weights:`` section: the admissible cone (default), a box or the sphere."""
    wcfg = data.get('weights', {}) or {}
    dim = lattice.dim
    kind = wcfg.get('distribution', 'cone')
    try:
        if kind == 'cone':
            eta = float(wcfg.get('eta', 0.1))
            if not 0.0 < eta <= 1.0:
                raise ValueError(f'weights.eta must be in (0, 1], got {eta}')
            return WeightSpace(dim, 'cone', cone=_admissible_cone(dim, eta, lattice.speed))
        if kind == 'box':
            return WeightSpace(dim, 'box', lower=np.asarray(wcfg.get('lower', -1.0), float),
                               upper=np.asarray(wcfg.get('upper', 1.0), float))
        if kind == 'sphere':
            return WeightSpace(dim, 'sphere')
        raise ValueError(f'weights.distribution must be sphere, box or cone, got {kind!r}')
    except ValueError as exc:
        raise ScenarioError(f'{src}: {exc}') from None


def lattice_scenario_from_dict(data: Mapping[str, Any], source: str = '<dict>'
                               ) -> LatticeScenario:
    """Check a parsed ``environment: lattice`` mapping and build its scenario."""
    src = source
    if not isinstance(data, Mapping):
        raise ScenarioError(f'{src}: a scenario file must hold a mapping at the top level')
    name = str(_need(data, 'name', src))
    try:
        sense = Sense.parse(data.get('sense', 'cost'))
    except ValueError as exc:
        raise ScenarioError(f'{src}: {exc}') from None
    if sense is not Sense.COST:
        raise ScenarioError(f'{src}: lattice scenarios are cost tasks (sense: cost)')
    lattice = _lattice(data, src)
    labels = {n: label for n, _, label in _area_items(data['areas'], src) if label}
    pairs = _start_goal_pairs(data, src)
    space = _weight_space(data, lattice, src)
    learn = data.get('learning', {}) or {}
    bank_size = int(learn.get('bank_size', 200))
    p = float(learn.get('p', 0.85))
    if bank_size < 2:
        raise ScenarioError(f'{src}: learning.bank_size must be >= 2')
    if not 0.5 < p <= 1.0:
        raise ScenarioError(f'{src}: learning.p must be in (0.5, 1]')

    scen = LatticeScenario(name=name, sense=sense, lattice=lattice, start_goal_pairs=tuple(pairs),
                           weight_space=space, bank_size=bank_size, p=p,
                           description=str(data.get('description', '')), source=src,
                           area_labels=labels)
    for k in range(len(pairs)):  # start/goal in free cells, goal reachable: checked here
        try:
            scen.planner(k)
        except ValueError as exc:
            raise ScenarioError(f'{src}: start_goal_pairs[{k}]: {exc}') from None
    return scen
