"""
What a drawing of a scenario shows, as plain JSON-able data: the browser and the PNG share it.

A *scene* is the static part (bounds, obstacles, named zones, start and goal, road lanes, the
other car's track); ``scene_of`` builds it from any ``Scenario`` by its ``environment``, through
``SCENE_BUILDERS`` (a new environment registers one function; unknown ones get an empty scene
drawn around the paths). ROS-free: the console node fills in the paths from its topics.
"""

from __future__ import annotations

from typing import Any, Callable, Optional, Sequence

import numpy as np
from pref_learning_ros.display.wording import label_of
from pref_learning_ros.environments.base import Scenario

# Path A, path B, the learned path, the other car: one palette for page, PNG and legend.
COLOURS = {'A': '#1f6fd1', 'B': '#e8590c', 'learned': '#2b8a3e', 'other': '#7b2cbf'}

Scene = dict[str, Any]


MAX_SCENE_SIDE = 256     # cells per side of a map drawn on the page (a larger one is coarsened)


def coarsen(mask: np.ndarray, cell: float, max_side: int = MAX_SCENE_SIDE
            ) -> tuple[np.ndarray, float]:
    """
    Return ``mask[y, x]`` max-pooled to at most ``max_side`` cells a side, and the new cell size.

    A coarse cell is true when any of its cells is, so an obstacle never disappears from the
    drawing; what the page gets is bounded (a 2000 x 2000 map was 63 MB of state).
    """
    m = np.asarray(mask, dtype=bool)
    k = max(1, -(-max(m.shape) // max_side))
    if k == 1:
        return m, cell
    h, w = -(-m.shape[0] // k) * k, -(-m.shape[1] // k) * k
    padded = np.zeros((h, w), dtype=bool)
    padded[:m.shape[0], :m.shape[1]] = m
    return padded.reshape(h // k, k, w // k, k).any(axis=(1, 3)), cell * k


def rects_of(mask: np.ndarray, cell: float, origin: tuple[float, float]) -> list[list[float]]:
    """Merge the true cells of ``mask[y, x]`` into horizontal runs ``[x0, y0, x1, y1]`` (m)."""
    out = []
    for y, row in enumerate(np.asarray(mask, dtype=bool)):
        x = 0
        while x < row.size:
            if not row[x]:
                x += 1
                continue
            x1 = x
            while x1 < row.size and row[x1]:
                x1 += 1
            out.append([origin[0] + x * cell, origin[1] + y * cell,
                        origin[0] + x1 * cell, origin[1] + (y + 1) * cell])
            x = x1
    return out


def lattice_scene(scenario: Any, pair: int = 0) -> Scene:
    """Return the scene of a grid scenario: racks, zones, start and goal of one pair."""
    lat = scenario.lattice
    c, (ox, oy) = lat.cell_size, lat.origin
    labels = scenario.display_names()
    zones = [{'name': a.name, 'label': label_of(a.name, labels),
              'rect': [ox + a.x0 * c, oy + a.y0 * c, ox + a.x1 * c, oy + a.y1 * c]}
             for a in lat.areas]
    sg = scenario.start_goal_pairs[pair]
    sx, sy, sh = sg.start
    gx, gy = sg.goal
    return {
        'environment': scenario.environment, 'name': scenario.name,
        'bounds': [ox, oy, ox + lat.width * c, oy + lat.height * c],
        'obstacles': rects_of(lat.occupied, c, lat.origin), 'zones': zones,
        'start': [ox + (sx + 0.5) * c, oy + (sy + 0.5) * c, sh * np.pi / 2],
        'goal': [ox + (gx + 0.5) * c, oy + (gy + 0.5) * c], 'lanes': [], 'other': None,
        'cell': c,
    }


def driver_scene(scenario: Any, pair: int = 0) -> Scene:
    """Return the scene of a Driver scenario: the road's lanes and the other car's track."""
    from pref_learning_ros.environments.driver.simulator import DT, LANE_WIDTH, LANES, STEPS
    human = scenario.human_poses
    robot_x0 = scenario.env.robot_x0
    ys = np.concatenate([human[:, 1], [robot_x0[1]]])
    return {
        'environment': scenario.environment, 'name': scenario.name,
        'bounds': [min(LANES) - 1.5 * LANE_WIDTH, float(ys.min()) - 0.2,
                   max(LANES) + 1.5 * LANE_WIDTH, float(ys.max()) + 0.6],
        'obstacles': [], 'zones': [],
        'start': [float(robot_x0[0]), float(robot_x0[1]), float(robot_x0[2])], 'goal': None,
        'lanes': [float(x) for x in LANES], 'lane_width': LANE_WIDTH,
        'other': {'poses': np.round(human, 4).tolist(),
                  'times': np.round(DT * np.arange(1, STEPS + 1), 4).tolist()},
        'cell': None,
    }


def map_scene(scenario: Any, pair: int = 0) -> Scene:
    """Return the scene of a map scenario: the map drawn small, named zones, start and goal."""
    from pref_learning_ros.environments.map.drawing import drawable_grid, zone_rects
    cells, res, (ox, oy) = drawable_grid(scenario.grid)
    sg = scenario.start_goal_pairs[pair]
    h, w = cells.shape
    labels = scenario.display_names()
    return {
        'environment': scenario.environment, 'name': scenario.name,
        'bounds': [ox, oy, ox + w * res, oy + h * res],
        'obstacles': rects_of(cells > 0, res, (ox, oy)),
        'zones': [{**z, 'label': label_of(z['name'], labels)}
                  for z in zone_rects(scenario.grid, scenario.zone_of, scenario.zone_names)],
        'start': [float(v) for v in sg.start], 'goal': [float(v) for v in sg.goal],
        'lanes': [], 'other': None, 'cell': res,
    }


SCENE_BUILDERS: dict[str, Callable[[Any, int], Scene]] = {
    'lattice': lattice_scene,
    'driver': driver_scene,
    'map': map_scene,
}


def scene_of(scenario: Scenario, pair: int = 0) -> Scene:
    """Return the scene of any scenario (an empty one, fitted to the paths, if unknown)."""
    build = SCENE_BUILDERS.get(scenario.environment)
    if build is not None:
        return build(scenario, pair)
    return {'environment': scenario.environment, 'name': scenario.name, 'bounds': None,
            'obstacles': [], 'zones': [], 'start': None, 'goal': None, 'lanes': [],
            'other': None, 'cell': None}


def path_json(poses: np.ndarray, times: Optional[np.ndarray] = None) -> dict[str, Any]:
    """Return a path as ``{'poses': [[x, y, yaw], ...], 'times': [...] or None}``."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(poses)):
        raise ValueError('path poses must be finite')
    return {'poses': np.round(poses, 4).tolist(),
            'times': None if times is None else np.round(np.asarray(times, float), 4).tolist()}


def bounds_with(scene: Scene, paths: Sequence[np.ndarray], margin: float = 0.05
                ) -> list[float]:
    """Return the scene's bounds, grown to hold every path (and a margin when fitted)."""
    pts = [np.asarray(p, dtype=float).reshape(-1, 3)[:, :2] for p in paths if len(p)]
    if scene.get('bounds') is not None:
        x0, y0, x1, y1 = scene['bounds']
    elif pts:
        allp = np.vstack(pts)
        x0, y0 = allp.min(axis=0)
        x1, y1 = allp.max(axis=0)
        pad = margin * max(x1 - x0, y1 - y0, 1.0)
        x0, y0, x1, y1 = x0 - pad, y0 - pad, x1 + pad, y1 + pad
    else:
        return [0.0, 0.0, 1.0, 1.0]
    for p in pts:
        x0, y0 = min(x0, float(p[:, 0].min())), min(y0, float(p[:, 1].min()))
        x1, y1 = max(x1, float(p[:, 0].max())), max(y1, float(p[:, 1].max()))
    return [float(x0), float(y0), float(x1), float(y1)]
