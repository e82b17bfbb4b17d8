"""
Nav2-facing conversions: ``OccupancyGrid`` <-> ``GridMap`` (origin yaw included), pose checks.

``OccupancyGrid.data`` is row-major from cell (0, 0) at ``info.origin`` (the bottom-left
corner), exactly ``GridMap.values[y, x]``; the origin's yaw comes from its quaternion. The mask
published back has the map's geometry, so Nav2's filter can overlay it cell for cell.
"""

from __future__ import annotations

import math
from typing import Optional

from builtin_interfaces.msg import Time
from nav_msgs.msg import OccupancyGrid
import numpy as np
from pref_learning_ros.environments.map.mapfile import GridMap

from .limits import MAX_COORD_M, QUATERNION_TOL
from .paths import quaternion_from_yaw, yaw_from_quaternion


def occupancy_to_gridmap(msg: OccupancyGrid) -> GridMap:
    """Convert a map message; raises ``ValueError`` saying what is wrong with a bad one."""
    i = msg.info
    w, h, res = int(i.width), int(i.height), float(i.resolution)
    if w < 1 or h < 1:
        raise ValueError(f'map is empty ({w} x {h} cells)')
    if not (math.isfinite(res) and res > 0):
        raise ValueError(f'map resolution must be > 0, got {res}')
    if not 1e-4 <= res <= 1e4:
        raise ValueError(f'map resolution must lie in 0.0001..10000 m, got {res:g}')
    p, q = i.origin.position, i.origin.orientation
    if not all(math.isfinite(float(v)) for v in (p.x, p.y, q.x, q.y, q.z, q.w)):
        raise ValueError('map origin is not finite')
    if abs(q.x) > 1e-6 or abs(q.y) > 1e-6:
        raise ValueError('map origin is tilted out of the plane (quaternion x/y non-zero)')
    check_xy(float(p.x), float(p.y), 'map origin')
    origin = (float(p.x), float(p.y), unit_yaw(q, 'map origin'))
    data = np.asarray(msg.data, dtype=np.int8)
    if data.size != w * h:
        raise ValueError(f'map data has {data.size} cells, info says {w} x {h}')
    if np.any((data < -1) | (data > 100)):
        raise ValueError('map values must lie in -1..100')
    return GridMap(data.reshape(h, w).copy(), res, origin)


def gridmap_to_msg(values: np.ndarray, grid: GridMap, frame_id: str,
                   stamp: Optional[Time] = None) -> OccupancyGrid:
    """Return ``values[y, x]`` (int, -1..100) as an ``OccupancyGrid`` with ``grid``'s geometry."""
    a = np.asarray(values)
    if a.shape != grid.values.shape:
        raise ValueError(f'values have shape {a.shape}, the map {grid.values.shape}')
    if np.any((a < -1) | (a > 100)):
        raise ValueError('values must lie in -1..100')
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp if stamp is not None else Time()
    msg.info.resolution = float(grid.resolution)
    msg.info.width, msg.info.height = grid.width, grid.height
    msg.info.origin.position.x = float(grid.origin[0])
    msg.info.origin.position.y = float(grid.origin[1])
    msg.info.origin.orientation = quaternion_from_yaw(grid.origin[2])
    msg.data = a.astype(np.int8).ravel().tolist()
    return msg


def check_frame(frame_id: str, expected: str, what: str) -> None:
    """Raise ``ValueError`` unless a message's frame is the map frame (no TF lookups here)."""
    if frame_id.lstrip('/') != expected.lstrip('/'):
        raise ValueError(f'{what} is in frame {frame_id!r}, expected {expected!r} (send poses '
                         'in the map frame, as RViz does with its fixed frame set to it)')


def check_xy(x: float, y: float, what: str) -> None:
    """Raise ``ValueError`` unless ``(x, y)`` is finite and within ``MAX_COORD_M`` of 0."""
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f'{what} has a non-finite position ({x}, {y})')
    if max(abs(x), abs(y)) > MAX_COORD_M:
        raise ValueError(f'{what} lies {max(abs(x), abs(y)):.3g} m from the origin, at most '
                         f'{MAX_COORD_M:g} m allowed')


def unit_yaw(q, what: str) -> float:
    """Return the yaw of quaternion ``q``; ``ValueError`` unless it is finite and unit length."""
    parts = (float(q.x), float(q.y), float(q.z), float(q.w))
    if not all(math.isfinite(v) and abs(v) <= 2.0 for v in parts):
        raise ValueError(f'{what} has an orientation that is not a unit quaternion {parts}')
    norm = math.sqrt(sum(v * v for v in parts))
    if abs(norm - 1.0) > QUATERNION_TOL:
        raise ValueError(f'{what} has an orientation that is not a unit quaternion (length '
                         f'{norm:.4g})')
    return yaw_from_quaternion(q)


def pose_xy_yaw(pose, what: str) -> tuple[float, float, float]:
    """
    Return ``(x, y, yaw)`` of a ``geometry_msgs/Pose``; ``ValueError`` saying what is wrong.

    The position must be finite and within ``MAX_COORD_M`` of the origin, the orientation a
    unit quaternion (within ``QUATERNION_TOL``), so that nothing downstream overflows when the
    pose becomes a cell index.
    """
    x, y = float(pose.position.x), float(pose.position.y)
    check_xy(x, y, what)
    return x, y, unit_yaw(pose.orientation, what)
