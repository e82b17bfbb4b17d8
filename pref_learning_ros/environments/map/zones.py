"""
Zones on a map: Nav2 filter masks (``zone_masks``), polygons in metres, or several of them.

The result is ``zone_of[y, x]`` over the map's cells (-1 outside every zone), the zone names in
the order of the features, their display labels, and the extra obstacles some masks add. A cell
belongs to a polygon when its centre lies inside it; one name may cover many polygons and many
mask values, and so many disconnected areas. Only free cells of the map count: two zones may
not share a free cell, and a zone must cover at least one. Every refusal is a ``ScenarioError``
naming the file and the zone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Optional, Sequence

import numpy as np
from pref_learning_ros.environments.map.mapfile import FREE, GridMap, OCCUPIED
from pref_learning_ros.environments.map.zone_masks import check_name, mask_source, MaskZones
from pref_learning_ros.errors import ScenarioError


@dataclass(frozen=True)
class Zones:
    """Zones of one map: cells, names (feature order), labels and extra obstacle cells."""

    zone_of: np.ndarray
    names: tuple[str, ...]
    labels: tuple[str, ...]
    obstacles: np.ndarray

    def apply_obstacles(self, grid: GridMap) -> GridMap:
        """Return ``grid`` with the masks' extra obstacles occupied (itself if there are none)."""
        if not np.any(self.obstacles):
            return grid
        values = np.where(self.obstacles, OCCUPIED, grid.values).astype(np.int8)
        return GridMap(values, grid.resolution, grid.origin)


class _Collect:
    """Zone cells gathered from several sources: one name may come from many of them."""

    def __init__(self, grid: GridMap):
        self.grid, self.free = grid, grid.values == FREE
        self.cells: dict[str, np.ndarray] = {}
        self.where: dict[str, str] = {}
        self.labels: dict[str, str] = {}
        self.what: dict[str, str] = {}       # how the zone was selected, for messages
        self.obstacles = np.zeros(grid.values.shape, dtype=bool)

    def add(self, name: str, cells: np.ndarray, where: str, label: Optional[str] = None,
            what: str = '') -> None:
        for other, have in self.cells.items():
            clash = have & cells & self.free
            if other != name and np.any(clash):
                raise ScenarioError(f'{where}: zone {name!r} overlaps zone {other!r} '
                                    f'(from {self.where[other]}) on {int(clash.sum())} free '
                                    'cells')
        self.cells[name] = self.cells.get(name, np.zeros(cells.shape, dtype=bool)) | cells
        self.where.setdefault(name, where)
        if what:
            self.what[name] = ', '.join(x for x in (self.what.get(name), what) if x)
        if label is not None:
            if self.labels.get(name, label) != label:
                raise ScenarioError(f'{where}: zone {name!r} has two labels, '
                                    f'{self.labels[name]!r} and {label!r}')
            self.labels[name] = label

    def done(self) -> Zones:
        if not self.cells:
            raise ScenarioError(f'{next(iter(self.where.values()), "zones")}: no zone is named')
        zone_of = np.full(self.grid.values.shape, -1, dtype=np.int32)
        usable = self.free & ~self.obstacles
        names = tuple(self.cells)
        for k, name in enumerate(names):
            cells = self.cells[name]
            zone_of[cells & (zone_of < 0)] = k
            if not np.any(cells & usable):
                how = f' ({self.what[name]})' if self.what.get(name) else ''
                raise ScenarioError(f'{self.where[name]}: zone {name!r}{how} covers no free cell '
                                    'of the map')
        return Zones(zone_of, names, tuple(self.labels.get(n, n) for n in names),
                     self.obstacles & self.free)


def _check_geometry(grid: GridMap, mask: GridMap, where: str) -> None:
    if not grid.same_geometry(mask):
        raise ScenarioError(f"{where}: the zone mask must have the map's size, resolution and "
                            f'origin ({grid.width}x{grid.height} at {grid.resolution} m, '
                            f'{grid.origin}); it has {mask.width}x{mask.height} at '
                            f'{mask.resolution} m, {mask.origin}')


def add_mask(col: _Collect, mask: GridMap, rules: MaskZones, where: Optional[str] = None
             ) -> None:
    """Add the zones and obstacles of one mask source."""
    w = where or rules.where
    _check_geometry(col.grid, mask, w)
    cells, obstacles = rules.apply(mask.values, col.free, w)
    labels = rules.labels()
    for name, hit in cells.items():
        what = ', '.join(r.text for r in rules.rules if r.name == name)
        col.add(name, hit, w, labels.get(name), what)
    col.obstacles |= obstacles


def add_polygons(col: _Collect, polygons: Sequence[Any], where: str) -> None:
    """Add ``[{name, label?, points: [[x, y], ...]}, ...]`` in map-frame metres."""
    if not isinstance(polygons, (list, tuple)) or not polygons:
        raise ScenarioError(f'{where}: zones.polygons must be a non-empty list')
    grid = col.grid
    my, mx = np.mgrid[0:grid.height, 0:grid.width]
    cx, cy = grid.cell_to_world(mx.ravel(), my.ravel())
    centres = np.column_stack([cx, cy])
    for k, poly in enumerate(polygons):
        w = f'{where}: zones.polygons[{k}]'
        if (not isinstance(poly, Mapping) or 'name' not in poly or 'points' not in poly
                or sorted(set(poly) - {'name', 'label', 'points'})):
            raise ScenarioError(f'{w}: expected {{name: ..., label: ..., points: [[x, y], ...]}}')
        pts = _points(poly['points'], w)
        u, v = grid.world_to_local(pts[:, 0], pts[:, 1])
        eps = 1e-9 * grid.resolution
        out = ((u < -eps) | (v < -eps) | (u > grid.width * grid.resolution + eps)
               | (v > grid.height * grid.resolution + eps))
        if np.any(out):
            bad = pts[int(np.nonzero(out)[0][0])].tolist()
            raise ScenarioError(f'{w}: point {bad} of zone {poly["name"]!r} lies outside the map')
        inside = points_in_polygon(centres, pts).reshape(grid.values.shape)
        label = poly.get('label')
        col.add(check_name(poly['name'], w), inside, w, None if label is None else str(label))


def zones_from_mask(grid: GridMap, mask: GridMap, table: Any, where: str
                    ) -> tuple[np.ndarray, tuple[str, ...]]:
    """Zones from one mask; ``table`` is a ``MaskZones`` or a ``{mask value: name}`` mapping."""
    rules = table if isinstance(table, MaskZones) else mask_source(
        {'values': table} if isinstance(table, Mapping) and table else {'values': None}, where)
    col = _Collect(grid)
    add_mask(col, mask, rules, where)
    z = col.done()
    return z.zone_of, z.names


def zones_from_polygons(grid: GridMap, polygons: Sequence[Any], where: str
                        ) -> tuple[np.ndarray, tuple[str, ...]]:
    """Zones from ``[{name, points: [[x, y], ...]}, ...]`` in map-frame metres."""
    col = _Collect(grid)
    add_polygons(col, polygons, where)
    z = col.done()
    return z.zone_of, z.names


def points_in_polygon(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule: which of ``points`` (n, 2) lie inside the polygon ``poly`` (k, 2)."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(points.shape[0], dtype=bool)
    for (x0, y0), (x1, y1) in zip(poly, np.roll(poly, -1, axis=0)):
        if y0 == y1:
            continue                  # a horizontal edge never crosses the rightward ray
        crosses = (y0 > y) != (y1 > y)
        x_at = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < x_at)
    return inside


def _points(raw: Any, where: str) -> np.ndarray:
    try:
        pts = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise ScenarioError(f'{where}: points must be [[x, y], ...] numbers') from None
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 3 or not np.all(np.isfinite(pts)):
        raise ScenarioError(f'{where}: points must be at least three finite [x, y] pairs')
    return pts


@dataclass(frozen=True)
class ZoneSpec:
    """
    A scenario's zone sources, kept so the zones can be drawn again on a live map.

    ``sources`` holds ``('mask', MaskZones, GridMap)`` and ``('polygons', list, where)``
    entries in the scenario's order (the order of the features).
    """

    sources: tuple

    @property
    def n_masks(self) -> int:
        return sum(1 for s in self.sources if s[0] == 'mask')

    def build(self, grid: GridMap, live_mask: Optional[GridMap] = None) -> Zones:
        """Zones on ``grid``: polygons drawn on it, masks from the files or ``live_mask``."""
        if live_mask is not None and self.n_masks != 1:
            raise ScenarioError(
                'zone_mask: the scenario draws its zones from polygons only, a live zone mask '
                'has nothing to replace' if not self.n_masks else
                f'zone_mask: the scenario reads its zones from {self.n_masks} masks; one live '
                'zone mask cannot stand for all of them')
        col = _Collect(grid)
        for kind, body, extra in self.sources:
            if kind == 'polygons':
                add_polygons(col, body, extra)
            elif live_mask is not None:
                add_mask(col, live_mask, body, 'zone_mask')
            elif not grid.same_geometry(extra):
                raise ScenarioError(
                    f'the map ({grid.width}x{grid.height} at {grid.resolution:g} m) does not '
                    f'have the geometry of the zone mask {body.where} ({extra.width}x'
                    f'{extra.height}); serve a zone mask for it on zone_mask')
            else:
                add_mask(col, extra, body)
        return col.done()
