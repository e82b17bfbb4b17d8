"""Check an ``environment: map`` scenario mapping and build its ``MapScenario``."""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Any, Mapping

import numpy as np
from pref_learning_ros.core.model import Sense, WeightSpace
from pref_learning_ros.environments.map.mapfile import GridMap, load_map_yaml, read_map_settings
from pref_learning_ros.environments.map.mask import mask_costs_from
from pref_learning_ros.environments.map.scenario import (build_lattice, MapScenario, PoseGoal,
                                                         Robot)
from pref_learning_ros.environments.map.zone_masks import mask_source
from pref_learning_ros.environments.map.zones import Zones, ZoneSpec
from pref_learning_ros.errors import ScenarioError

_ROBOT_KEYS = ('planning_resolution', 'robot_radius', 'headings', 'speed', 'rotation_time',
               'path_spacing')


def _need(d: Any, key: str, where: str) -> Any:
    if not isinstance(d, Mapping):
        raise ScenarioError(f'{where}: expected a mapping')
    if key not in d:
        raise ScenarioError(f'{where}: missing key {key!r}')
    return d[key]


def _floats(value: Any, n: int, where: str) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ScenarioError(f'{where}: expected a list of {n} numbers, got {value!r}')
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ScenarioError(f'{where}: expected numbers, got {value!r}') from None
    if not all(math.isfinite(v) for v in out):
        raise ScenarioError(f'{where}: expected finite numbers, got {value!r}')
    return out


def _file(value: Any, base: FsPath, where: str) -> FsPath:
    if not isinstance(value, str) or not value.strip():
        raise ScenarioError(f'{where}: expected a file path, got {value!r}')
    path = FsPath(value)
    path = path if path.is_absolute() else base / path
    if not path.is_file():
        raise ScenarioError(f'{where}: file {str(path)!r} does not exist')
    return path


def robot_from(cfg: Any, where: str) -> Robot:
    """Check the ``planning:`` block: positive sizes, 8 or 16 headings, turns that cost time."""
    cfg = cfg or {}
    if not isinstance(cfg, Mapping):
        raise ScenarioError(f'{where}: planning must be a mapping')
    unknown = sorted(set(cfg) - set(_ROBOT_KEYS))
    if unknown:
        raise ScenarioError(f'{where}: planning: unknown keys {unknown} (known: {_ROBOT_KEYS})')
    vals = {}
    for key in _ROBOT_KEYS:
        raw = cfg.get(key, getattr(Robot, key))
        try:
            v = float(raw)
        except (TypeError, ValueError):
            raise ScenarioError(f'{where}: planning.{key} must be a number, got {raw!r}') from None
        if not math.isfinite(v) or v < 0 or (v == 0 and key != 'robot_radius'):
            raise ScenarioError(f'{where}: planning.{key} must be > 0, got {raw!r}')
        vals[key] = v
    if vals['headings'] not in (8, 16):
        raise ScenarioError(f'{where}: planning.headings must be 8 or 16, got {cfg["headings"]!r}')
    vals['headings'] = int(vals['headings'])
    return Robot(**vals)


def zones_from(cfg: Any, grid: GridMap, base: FsPath, where: str) -> tuple[Zones, ZoneSpec]:
    """Zones from ``zones:``: one source (``mask`` + selectors, or ``polygons``) or a list."""
    sources_raw = cfg if isinstance(cfg, list) else [cfg]
    if not sources_raw:
        raise ScenarioError(f'{where}: zones must not be empty')
    sources = []
    for k, src in enumerate(sources_raw):
        w = where if not isinstance(cfg, list) else f'{where}: zones[{k}]'
        if not isinstance(src, Mapping) or (('mask' in src) == ('polygons' in src)):
            raise ScenarioError(f'{w}: each zone source needs exactly one of mask (with values, '
                                'filter_values, ranges or obstacles) or polygons')
        if 'polygons' in src:
            if sorted(set(src) - {'polygons'}):
                raise ScenarioError(f'{w}: a polygons source takes no other keys, got '
                                    f'{sorted(src)}')
            sources.append(('polygons', src['polygons'], w))
            continue
        path = _file(src['mask'], base, f'{w}: zones.mask')
        reading = read_map_settings(path)
        mask = load_map_yaml(path)
        sources.append(('mask', mask_source(src, str(path), reading), mask))
    spec = ZoneSpec(tuple(sources))
    return spec.build(grid), spec


def cone_space(dim: int, speed: float, cfg: Any, where: str) -> WeightSpace:
    """Build the weight space: ``cone`` (w_time > 0, w_i >= -(1 - eta) w_time / v) or ``box``."""
    cfg = cfg or {}
    kind = cfg.get('distribution', 'cone')
    if kind == 'box':
        return WeightSpace(dim, 'box', lower=np.asarray(cfg.get('lower', -1.0), float),
                           upper=np.asarray(cfg.get('upper', 1.0), float))
    if kind != 'cone':
        raise ScenarioError(f'{where}: weights.distribution must be cone or box, got {kind!r}')
    eta = float(cfg.get('eta', 0.1))
    if not 0.0 < eta <= 1.0:
        raise ScenarioError(f'{where}: weights.eta must be in (0, 1], got {eta}')
    g = np.zeros((dim, dim))
    g[0, -1] = 1.0
    for i in range(dim - 1):
        g[i + 1, i] = 1.0
        g[i + 1, -1] = (1.0 - eta) / speed
    return WeightSpace(dim, 'cone', cone=g)


def map_scenario_from_dict(data: Mapping[str, Any], source: str = '<dict>') -> MapScenario:
    """Check a parsed ``environment: map`` mapping and build its scenario."""
    src = source
    base = FsPath(source).parent if source != '<dict>' else FsPath.cwd()
    name = str(_need(data, 'name', src))
    if str(data.get('sense', 'cost')).lower() != 'cost':
        raise ScenarioError(f'{src}: map scenarios are cost tasks (sense: cost)')
    grid = load_map_yaml(_file(_need(data, 'map', src), base, f'{src}: map'))
    zones, spec = zones_from(_need(data, 'zones', src), grid, base, src)
    grid = zones.apply_obstacles(grid)
    robot = robot_from(data.get('planning'), src)
    try:
        lattice = build_lattice(grid, zones.zone_of, zones.names, robot)
    except ValueError as exc:
        raise ScenarioError(f'{src}: planning: {exc}') from None
    pairs_raw = _need(data, 'start_goal_pairs', src)
    if not isinstance(pairs_raw, list) or not pairs_raw:
        raise ScenarioError(f'{src}: start_goal_pairs must be a non-empty list')
    pairs = []
    for k, pr in enumerate(pairs_raw):
        w = f'{src}: start_goal_pairs[{k}]'
        st = _floats(_need(pr, 'start', w), 3, f'{w}.start')
        pairs.append(PoseGoal(st, _floats(_need(pr, 'goal', w), 2, f'{w}.goal')))
    space = cone_space(lattice.dim, robot.speed, data.get('weights'), src)
    learn = data.get('learning', {}) or {}
    bank_size, p = int(learn.get('bank_size', 200)), float(learn.get('p', 0.85))
    if bank_size < 2 or not 0.5 < p <= 1.0:
        raise ScenarioError(f'{src}: need learning.bank_size >= 2 and learning.p in (0.5, 1]')
    scen = MapScenario(name, Sense.COST, grid, zones.zone_of, zones.names, robot, lattice,
                       tuple(pairs), space, bank_size, p, str(data.get('description', '')), src,
                       spec, zone_labels=zones.labels, extra_obstacles=zones.obstacles,
                       mask_costs=mask_costs_from(data.get('preference_mask'), src))
    for k in range(len(pairs)):
        try:
            scen.planner(k)
        except ValueError as exc:
            raise ScenarioError(f'{src}: start_goal_pairs[{k}]: {exc}') from None
    return scen
