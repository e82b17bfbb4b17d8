"""
The robot-scale state lattice over a map: inflated obstacles, 8 or 16 headings, edge features.

Nodes sit at the centres of a coarse grid (``planning_resolution`` metres) laid over the map in
its own, grid-aligned frame. A state is ``(node, heading)``. Moves are *forward* along the
heading to the neighbouring node in that direction (length ``P``, ``P√2`` or ``P√5``) and
*turns in place* to the next heading either way (time ``rotation_time`` per 90°, in proportion
to the angle turned).

Safety is checked at full map resolution. A map cell is *unsafe* when it is blocked (occupied or
unknown) or its centre lies within ``robot_radius + (√2 + ¼)·resolution`` of a blocked cell's
centre. A move is allowed only if every sample along it (spaced at most a quarter map cell) lies
in a safe cell. The margin makes this conservative: every point of an allowed move keeps at
least ``robot_radius`` from every blocked cell (as a square), so the robot's disc never touches
one. Features of a forward move: the metres inside each zone (each quarter-cell sub-segment
counts for the zone of its midpoint's cell), then the time; turns carry time only.
"""

from __future__ import annotations

import math

import numpy as np
from pref_learning_ros.environments.map.mapfile import GridMap
from pref_learning_ros.environments.map.search import search
from scipy.ndimage import distance_transform_edt

DIRECTIONS = {
    8: ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)),
    16: ((1, 0), (2, 1), (1, 1), (1, 2), (0, 1), (-1, 2), (-1, 1), (-2, 1),
         (-1, 0), (-2, -1), (-1, -1), (-1, -2), (0, -1), (1, -2), (1, -1), (2, -1)),
}
SAMPLES_PER_CELL = 4          # samples per map cell along every move (spacing res / 4)


def unsafe_cells(blocked: np.ndarray, resolution: float, robot_radius: float) -> np.ndarray:
    """Map cells the robot centre may not be in (see the module docstring for the margin)."""
    if not np.any(blocked):
        return np.zeros(blocked.shape, dtype=bool)
    dist = distance_transform_edt(~blocked) * resolution
    margin = robot_radius + resolution * (math.sqrt(2.0) + 1.0 / SAMPLES_PER_CELL)
    return blocked | (dist <= margin)


class MapLattice:
    """States, edges and per-edge features of the lattice over one map and its zones."""

    def __init__(self, grid: GridMap, zone_of: np.ndarray, zone_names: tuple[str, ...],
                 planning_resolution: float, robot_radius: float, headings: int,
                 speed: float, rotation_time: float):
        if headings not in DIRECTIONS:
            raise ValueError(f'headings must be 8 or 16, got {headings}')
        if planning_resolution < grid.resolution:
            raise ValueError(f'planning_resolution {planning_resolution} m is finer than the '
                             f'map ({grid.resolution} m)')
        if speed <= 0 or rotation_time < 0 or robot_radius < 0:
            raise ValueError('need speed > 0, rotation_time >= 0 and robot_radius >= 0')
        self.grid = grid
        self.zone_of = np.asarray(zone_of, dtype=np.int32)
        self.feature_names = tuple(zone_names) + ('time',)
        self.dim = len(self.feature_names)
        self.step = float(planning_resolution)
        self.robot_radius = float(robot_radius)
        self.speed, self.rotation_time = float(speed), float(rotation_time)
        self.dirs = np.array(DIRECTIONS[headings])
        self.headings = headings
        self.yaws = np.arctan2(self.dirs[:, 1], self.dirs[:, 0])
        self.nx = int(math.floor(grid.width * grid.resolution / self.step + 1e-9))
        self.ny = int(math.floor(grid.height * grid.resolution / self.step + 1e-9))
        if self.nx < 2 or self.ny < 2:
            raise ValueError(f'the map is smaller than 2x2 planning cells of {self.step} m')
        self.unsafe = unsafe_cells(grid.blocked, grid.resolution, robot_radius)
        ii, jj = np.meshgrid(np.arange(self.nx), np.arange(self.ny))
        self.node_free = ~self._unsafe_at((ii + 0.5) * self.step, (jj + 0.5) * self.step)
        fj, fi = np.nonzero(self.node_free)             # states exist at free nodes only
        self.free_nodes = np.column_stack([fi, fj])
        self.node_index = np.full(self.node_free.shape, -1, dtype=np.int64)
        self.node_index[fj, fi] = np.arange(fi.size)
        self._build_edges()

    @property
    def n_states(self) -> int:
        return int(self.free_nodes.shape[0]) * self.headings

    def _cell_at(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r = self.grid.resolution
        mx = np.clip(np.floor(u / r).astype(np.int64), 0, self.grid.width - 1)
        my = np.clip(np.floor(v / r).astype(np.int64), 0, self.grid.height - 1)
        return mx, my

    def _unsafe_at(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        mx, my = self._cell_at(u, v)
        return self.unsafe[my, mx]

    def state(self, i: int, j: int, h: int) -> int:
        """Return the index of the state at node column ``i``, row ``j`` with heading ``h``."""
        return int(self.node_index[j, i]) * self.headings + h

    def node_local(self, states: np.ndarray) -> np.ndarray:
        """Grid-aligned metres ``(u, v)`` of the nodes of ``states``, (n, 2)."""
        ij = self.free_nodes[np.asarray(states) // self.headings]
        return (ij + 0.5) * self.step

    def _forward(self, h: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        dx, dy = (int(c) for c in self.dirs[h])
        i0, i1 = max(0, -dx), self.nx - max(0, dx)
        j0, j1 = max(0, -dy), self.ny - max(0, dy)
        jj, ii = np.mgrid[j0:j1, i0:i1]
        ii, jj = ii.ravel(), jj.ravel()
        ok = self.node_free[jj, ii] & self.node_free[jj + dy, ii + dx]
        ii, jj = ii[ok], jj[ok]
        length = self.step * math.hypot(dx, dy)
        n = max(1, math.ceil(length * SAMPLES_PER_CELL / self.grid.resolution))
        t = np.arange(n + 1) / n
        u0, v0 = (ii + 0.5) * self.step, (jj + 0.5) * self.step
        su = u0[:, None] + t[None, :] * dx * self.step
        sv = v0[:, None] + t[None, :] * dy * self.step
        safe = ~np.any(self._unsafe_at(su, sv), axis=1)
        mid = (t[:-1] + t[1:]) / 2
        mx, my = self._cell_at(u0[safe, None] + mid * dx * self.step,
                               v0[safe, None] + mid * dy * self.step)
        zone = self.zone_of[my, mx]
        feats = np.zeros((int(safe.sum()), self.dim))
        rows = np.repeat(np.arange(feats.shape[0]), n)
        z = zone.ravel()
        np.add.at(feats, (rows[z >= 0], z[z >= 0]), length / n)
        feats[:, -1] = length / self.speed
        ii, jj = ii[safe], jj[safe]
        src = self.node_index[jj, ii] * self.headings + h
        dst = self.node_index[jj + dy, ii + dx] * self.headings + h
        return src, dst, feats

    def _build_edges(self) -> None:
        parts = [self._forward(h) for h in range(self.headings)]
        node = np.arange(self.free_nodes.shape[0])
        for turn in (1, -1):
            for h in range(self.headings):
                h2 = (h + turn) % self.headings
                angle = abs(math.remainder(self.yaws[h2] - self.yaws[h], 2 * math.pi))
                f = np.zeros((node.size, self.dim))
                f[:, -1] = self.rotation_time * angle / (math.pi / 2)
                parts.append((node * self.headings + h, node * self.headings + h2, f))
        self.edge_src = np.concatenate([p[0] for p in parts]).astype(np.int64)
        self.edge_dst = np.concatenate([p[1] for p in parts]).astype(np.int64)
        self.edge_features = np.concatenate([p[2] for p in parts])
        order = np.lexsort((self.edge_dst, self.edge_src))
        self.edge_src, self.edge_dst = self.edge_src[order], self.edge_dst[order]
        self.edge_features = self.edge_features[order]
        self.indptr = np.searchsorted(self.edge_src, np.arange(self.n_states + 1)).astype(np.int32)
        self.indices = self.edge_dst.astype(np.int32)
        self._keys = self.edge_src * self.n_states + self.edge_dst     # sorted: (src, dst)
        f = np.ascontiguousarray(self.edge_features)   # distinct rows, via one byte string each
        rows, self.edge_row = np.unique(f.view(np.dtype((np.void, f.itemsize * f.shape[1])))
                                        .ravel(), return_inverse=True)
        self.distinct_features = rows.view(f.dtype).reshape(-1, f.shape[1])
        self.edge_features = f
        node = self.edge_src // self.headings, self.edge_dst // self.headings
        fwd = np.nonzero(node[0] != node[1])[0]        # the node graph: forward moves only
        fwd = fwd[np.argsort(node[1][fwd], kind='stable')]
        n_nodes = int(self.free_nodes.shape[0])
        self.node_graph = (np.searchsorted(node[1][fwd], np.arange(n_nodes + 1)).astype(np.int32),
                           node[0][fwd].astype(np.int32), fwd)   # by destination: reversed
        self._reverse = None

    def edge_costs(self, w: np.ndarray) -> np.ndarray:
        """Return every edge's cost ``features · w`` (through the distinct feature rows)."""
        return (self.distinct_features @ np.asarray(w, float))[self.edge_row]

    def turning_to(self, node: int) -> np.ndarray:
        """
        Return each state's least turning time (seconds) to any state of ``node`` (inf: none).

        Weight-free: forward moves cost nothing here. Every path from a state to ``node`` turns
        at least this long, so it costs at least ``w_time`` times this in its turns.
        """
        if self._reverse is None:                 # edges by destination: the reversed graph
            order = np.argsort(self.edge_dst, kind='stable')
            ptr = np.searchsorted(self.edge_dst[order], np.arange(self.n_states + 1))
            self._reverse = (ptr.astype(np.int32), self.edge_src[order].astype(np.int32), order)
        ptr, src, order = self._reverse
        turn = np.where(self.edge_src // self.headings == self.edge_dst // self.headings,
                        self.edge_features[:, -1], 0.0)
        goals = int(node) * self.headings + np.arange(self.headings)
        g, _, _ = search(ptr, src, turn[order], np.zeros(self.n_states), goals)
        return g

    @property
    def n_edges(self) -> int:
        return int(self.edge_src.size)

    def edge_ids(self, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
        """Return the indices of the edges ``src -> dst`` (each pair must be an edge)."""
        key = np.asarray(src, np.int64) * self.n_states + np.asarray(dst, np.int64)
        keys = self._keys
        pos = np.searchsorted(keys, key)
        if np.any(pos >= keys.size) or np.any(keys[np.minimum(pos, keys.size - 1)] != key):
            raise ValueError('not a lattice edge')
        return pos

    def snap(self, x: float, y: float) -> tuple[int, int]:
        """Return the free node nearest to map-frame ``(x, y)`` within one planning cell."""
        u, v = self.grid.world_to_local(x, y)
        fi, fj = float(u) / self.step - 0.5, float(v) / self.step - 0.5
        best, best_d = None, math.inf
        for j in range(math.floor(fj) - 1, math.floor(fj) + 3):
            for i in range(math.floor(fi) - 1, math.floor(fi) + 3):
                if 0 <= i < self.nx and 0 <= j < self.ny and self.node_free[j, i]:
                    d = math.hypot(i - fi, j - fj)
                    if d < best_d and d <= 1.0 + 1e-9:
                        best, best_d = (i, j), d
        if best is None:
            mx, _ = self.grid.world_to_cell(x, y)
            if int(mx) < 0:
                raise ValueError(f'({x:.3f}, {y:.3f}) is off the map')
            raise ValueError(f'({x:.3f}, {y:.3f}) is inside an obstacle or unknown cell, or '
                             f'within the robot radius ({self.robot_radius} m) of one')
        return best

    def nearest_heading(self, yaw: float) -> int:
        """Return the lattice heading closest to a map-frame yaw."""
        local = yaw - self.grid.origin[2]
        diff = np.abs(np.remainder(self.yaws - local + math.pi, 2 * math.pi) - math.pi)
        return int(np.argmin(diff))
