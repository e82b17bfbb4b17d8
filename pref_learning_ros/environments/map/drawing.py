"""
A map scenario drawn small: the map downsampled for a terminal or a browser, zones as rectangles.

``drawable_grid`` turns the full-resolution map into at most ``max_cells`` cells along its longer
side (``planner/map``, the grid the operator's terminal and console draw for a lattice
scenario): a coarse cell is occupied (100) when at least a quarter of its map cells are blocked,
so thin racks and walls stay visible, unknown (-1) when all of them are unknown, else free (0).
``zone_rects`` gives each zone as a few axis-aligned rectangles in map metres (runs of the
downsampled zone grid merged across rows), named, as a lattice scenario's zones are. The map's
origin yaw is not drawn (the drawing is in the map's own grid-aligned frame).
"""

from __future__ import annotations

import math

import numpy as np
from pref_learning_ros.environments.map.mapfile import GridMap

__all__ = ['drawable_grid', 'zone_rects']


def _factor(grid: GridMap, max_cells: int) -> int:
    return max(1, math.ceil(max(grid.width, grid.height) / max_cells))


def _pool(a: np.ndarray, f: int, fill) -> np.ndarray:
    """Pad ``a[y, x]`` to multiples of ``f`` and return it as ``(h/f, f, w/f, f)`` blocks."""
    h, w = a.shape
    H, W = math.ceil(h / f), math.ceil(w / f)
    out = np.full((H * f, W * f), fill, dtype=a.dtype)
    out[:h, :w] = a
    return out.reshape(H, f, W, f)


def drawable_grid(grid: GridMap, max_cells: int = 64) -> tuple[np.ndarray, float, tuple]:
    """Return ``(values[y, x] in {-1, 0, 100}, resolution, origin xy)`` of the drawn map."""
    f = _factor(grid, max_cells)
    vals = np.asarray(grid.values)
    blocked = np.nanmean(_pool((vals != 0).astype(np.float32), f, np.nan), axis=(1, 3))
    unknown = np.nanmean(_pool((vals < 0).astype(np.float32), f, np.nan), axis=(1, 3))
    out = np.where(blocked >= 0.25, 100, 0).astype(np.int8)
    out[unknown >= 1.0] = -1
    return out, grid.resolution * f, (float(grid.origin[0]), float(grid.origin[1]))


def zone_rects(grid: GridMap, zone_of: np.ndarray, names: tuple[str, ...],
               max_cells: int = 64) -> list[dict]:
    """Return ``[{'name', 'rect': [x0, y0, x1, y1]}, ...]`` covering each zone (map metres)."""
    f = _factor(grid, max_cells)
    blocks = _pool(np.asarray(zone_of), f, -1).transpose(0, 2, 1, 3).reshape(
        math.ceil(grid.height / f), math.ceil(grid.width / f), f * f)
    cell = grid.resolution * f
    ox, oy = float(grid.origin[0]), float(grid.origin[1])
    out = []
    for k, name in enumerate(names):
        mask = (blocks == k).mean(axis=2) >= 0.5 * np.mean(blocks >= 0, axis=2).clip(1e-9)
        mask &= np.any(blocks == k, axis=2)
        for x0, y0, x1, y1 in _merged_runs(mask):
            out.append({'name': name, 'rect': [ox + x0 * cell, oy + y0 * cell,
                                               ox + x1 * cell, oy + y1 * cell]})
    return out


def _merged_runs(mask: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Rectangles ``(x0, y0, x1, y1)`` in cells: row runs, merged with equal runs above."""
    done: list[list[int]] = []
    open_: dict[tuple[int, int], list[int]] = {}
    for y, row in enumerate(mask):
        edges = np.flatnonzero(np.diff(np.concatenate([[0], row.astype(np.int8), [0]])))
        runs = set(zip(edges[::2].tolist(), edges[1::2].tolist()))
        for key in list(open_):
            if key not in runs:
                done.append(open_.pop(key))
        for x0, x1 in runs:
            if (x0, x1) in open_:
                open_[(x0, x1)][3] = y + 1
            else:
                open_[(x0, x1)] = [x0, y, x1, y + 1]
    return [tuple(r) for r in done + list(open_.values())]
