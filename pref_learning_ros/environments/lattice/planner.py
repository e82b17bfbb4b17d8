"""
Exact shortest paths on a 4-heading state lattice over a grid map (the Mobile task's planner).

A state is ``(x, y, h)``: a free cell and a heading ``h ∈ {E, N, W, S}``. The motion primitives
are *forward one cell* (length ``cell_size``, time ``cell_size / speed``) into a free in-bounds
cell, and *rotate ±90°* in place (length 0, time ``rotation_time``). Each edge's feature vector is
computed once: metres inside each area (half of a forward move counts for its start cell, half
for its end cell) and, last, the time. Plans for many weights run as one Dijkstra call over a
block-diagonal stack of lattice copies, so planning is vectorised in the weights.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from pref_learning_ros.core.model import check_weights, Path, Sense
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

HEADINGS = ('E', 'N', 'W', 'S')
_STEP = np.array([(1, 0), (0, 1), (-1, 0), (0, -1)])


@dataclass(frozen=True)
class Area:
    """A named rectangle of cells ``[x0, x1) × [y0, y1)``."""

    name: str
    x0: int
    x1: int
    y0: int
    y1: int


class Lattice:
    """
    The state lattice of a grid: states, edges and per-edge features.

    ``occupied`` is a boolean array indexed ``[y, x]`` (row 0 is the bottom row, as in
    ``nav_msgs/OccupancyGrid``). Cells may belong to at most one area.
    """

    def __init__(self, occupied: np.ndarray, cell_size: float, areas: Sequence[Area],
                 speed: float, rotation_time: float, origin: tuple[float, float] = (0.0, 0.0)):
        occupied = np.asarray(occupied, dtype=bool)
        if occupied.ndim != 2:
            raise ValueError('occupancy must be a 2-D array indexed [y, x]')
        if cell_size <= 0 or speed <= 0 or rotation_time < 0:
            raise ValueError('cell_size and speed must be > 0 and rotation_time >= 0')
        self.occupied = occupied
        self.height, self.width = occupied.shape
        self.cell_size = float(cell_size)
        self.speed = float(speed)
        self.rotation_time = float(rotation_time)
        self.origin = (float(origin[0]), float(origin[1]))
        self.areas = tuple(areas)
        self.dim = len(self.areas) + 1
        self.feature_names = tuple(a.name for a in self.areas) + ('time',)

        area_of = np.full(occupied.shape, -1, dtype=int)
        for k, a in enumerate(self.areas):
            if not (0 <= a.x0 < a.x1 <= self.width and 0 <= a.y0 < a.y1 <= self.height):
                raise ValueError(f'area {a.name!r} [{a.x0},{a.x1})x[{a.y0},{a.y1}) lies outside '
                                 f'the {self.width}x{self.height} grid')
            block = area_of[a.y0:a.y1, a.x0:a.x1]
            if np.any(block >= 0):
                raise ValueError(f'area {a.name!r} overlaps area '
                                 f'{self.areas[int(block[block >= 0][0])].name!r}')
            block[...] = k
        self.area_of = area_of

        free_y, free_x = np.nonzero(~occupied)
        self.cell_index = np.full(occupied.shape, -1, dtype=int)
        self.cell_index[free_y, free_x] = np.arange(free_x.size)
        self.cells = np.column_stack([free_x, free_y])
        self.n_states = 4 * free_x.size
        self._build_edges()

    def state(self, x: int, y: int, h: int) -> int:
        return 4 * int(self.cell_index[y, x]) + int(h)

    def is_free(self, x: int, y: int) -> bool:
        return bool(0 <= x < self.width and 0 <= y < self.height and not self.occupied[y, x])

    def _build_edges(self) -> None:
        n_cells = self.cells.shape[0]
        cell = np.repeat(np.arange(n_cells), 4)
        head = np.tile(np.arange(4), n_cells)
        src_l, dst_l, feat_l = [], [], []
        half = 0.5 * self.cell_size
        t_fwd = self.cell_size / self.speed
        # forward moves
        nxt = self.cells[cell] + _STEP[head]
        inside = ((nxt[:, 0] >= 0) & (nxt[:, 0] < self.width)
                  & (nxt[:, 1] >= 0) & (nxt[:, 1] < self.height))
        ok = np.zeros(cell.size, dtype=bool)
        ok[inside] = ~self.occupied[nxt[inside, 1], nxt[inside, 0]]
        s = 4 * cell[ok] + head[ok]
        tgt_cell = self.cell_index[nxt[ok, 1], nxt[ok, 0]]
        d = 4 * tgt_cell + head[ok]
        f = np.zeros((s.size, self.dim))
        a_from = self.area_of[self.cells[cell[ok], 1], self.cells[cell[ok], 0]]
        a_to = self.area_of[nxt[ok, 1], nxt[ok, 0]]
        rows = np.arange(s.size)
        np.add.at(f, (rows[a_from >= 0], a_from[a_from >= 0]), half)
        np.add.at(f, (rows[a_to >= 0], a_to[a_to >= 0]), half)
        f[:, -1] = t_fwd
        src_l.append(s)
        dst_l.append(d)
        feat_l.append(f)
        # rotations by ±90° in place
        for turn in (1, 3):
            s = 4 * cell + head
            d = 4 * cell + (head + turn) % 4
            f = np.zeros((s.size, self.dim))
            f[:, -1] = self.rotation_time
            src_l.append(s)
            dst_l.append(d)
            feat_l.append(f)
        self.edge_src = np.concatenate(src_l)
        self.edge_dst = np.concatenate(dst_l)
        self.edge_features = np.concatenate(feat_l)
        self.n_edges = self.edge_src.size
        # edges sorted by (src, dst) key, for predecessor -> edge look-ups
        key = self.edge_src * self.n_states + self.edge_dst
        self._key_order = np.argsort(key, kind='stable')
        self._sorted_keys = key[self._key_order]

    def reachable(self, start: int) -> np.ndarray:
        """Boolean mask over states reachable from ``start`` (ignoring costs)."""
        g = csr_matrix((np.ones(self.n_edges), (self.edge_src, self.edge_dst)),
                       shape=(self.n_states, self.n_states))
        return np.isfinite(dijkstra(g, indices=start, unweighted=True))

    def edge_ids(self, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
        key = np.asarray(src) * self.n_states + np.asarray(dst)
        pos = np.searchsorted(self._sorted_keys, key)
        return self._key_order[pos]

    def edge_costs(self, weights: np.ndarray) -> np.ndarray:
        """Edge costs for each weight row: shape (n_edges, n_weights)."""
        return self.edge_features @ np.atleast_2d(weights).T

    def pose_of_states(self, states: np.ndarray) -> np.ndarray:
        """World poses ``(x, y, yaw)`` of lattice states: cell centres, heading angles."""
        states = np.asarray(states, dtype=int)
        c = self.cells[states // 4]
        x = self.origin[0] + (c[:, 0] + 0.5) * self.cell_size
        y = self.origin[1] + (c[:, 1] + 0.5) * self.cell_size
        yaw = (states % 4) * (np.pi / 2)
        return np.column_stack([x, y, yaw])


class LatticePlanner:
    """Optimal (minimum-cost) paths between one start state and one goal cell (any heading)."""

    sense = Sense.COST
    batch_exact = False       # batched edge costs may round otherwise (``base.Planner``)

    def __init__(self, lattice: Lattice, start: tuple[int, int, int], goal: tuple[int, int]):
        self.lattice = lattice
        sx, sy, sh = start
        gx, gy = goal
        for what, (x, y) in (('start', (sx, sy)), ('goal', (gx, gy))):
            if not lattice.is_free(x, y):
                raise ValueError(f'{what} cell ({x}, {y}) is outside the grid or inside an '
                                 'obstacle')
        self.start = lattice.state(sx, sy, sh)
        self.goal_states = np.array([lattice.state(gx, gy, h) for h in range(4)])
        if not np.any(lattice.reachable(self.start)[self.goal_states]):
            raise ValueError(f'goal cell ({gx}, {gy}) cannot be reached from start '
                             f'({sx}, {sy}, {HEADINGS[sh]})')
        self.dim = lattice.dim
        self.feature_names = lattice.feature_names

    def optimal_path(self, weights: np.ndarray) -> Path:
        """Plan the minimum-cost path for one weight vector."""
        return self.optimal_paths(np.atleast_2d(check_weights(weights, self.dim)))[0]

    def optimal_paths(self, weights: np.ndarray, block: int = 256) -> list[Path]:
        """Minimum-cost paths for each row of ``weights`` (vectorised Dijkstra)."""
        w = np.atleast_2d(check_weights(weights, self.dim))
        out: list[Path] = []
        for lo in range(0, w.shape[0], block):
            out.extend(self._plan_block(w[lo:lo + block]))
        return out

    def _plan_block(self, w: np.ndarray) -> list[Path]:
        lat = self.lattice
        n, v = w.shape[0], lat.n_states
        cost = lat.edge_costs(w)                                  # (E, n)
        if np.any(cost <= 0.0):
            bad = int(np.nonzero(np.any(cost <= 0.0, axis=0))[0][0])
            raise ValueError(f'weights row {bad} gives a non-positive edge cost: the weights '
                             'lie outside the admissible set of this scenario')
        offs = (np.arange(n) * v)[None, :]
        src = (lat.edge_src[:, None] + offs).ravel(order='F')
        dst = (lat.edge_dst[:, None] + offs).ravel(order='F')
        g = csr_matrix((cost.ravel(order='F'), (src, dst)), shape=(n * v, n * v))
        starts = self.start + np.arange(n) * v
        dist, pred = dijkstra(g, indices=starts, min_only=True, return_predecessors=True)[:2]
        goals = self.goal_states[None, :] + offs.T                # (n, 4)
        best = goals[np.arange(n), np.argmin(dist[goals], axis=1)]
        # walk predecessors back for all copies at once
        chains = [best]
        cur = best
        while True:
            nxt = pred[cur]
            live = nxt >= 0
            if not np.any(live):
                break
            cur = np.where(live, nxt, cur)
            chains.append(np.where(live, nxt, -1))
        trail = np.stack(chains[::-1], axis=1)                    # (n, L), -1 padded on left
        paths = []
        for k in range(n):
            st = trail[k][trail[k] >= 0] - k * v
            eids = lat.edge_ids(st[:-1], st[1:])
            feats = lat.edge_features[eids].sum(axis=0)
            step_t = lat.edge_features[eids, -1]
            times = np.concatenate([[0.0], np.cumsum(step_t)])
            paths.append(Path(poses=lat.pose_of_states(st), features=feats, times=times,
                              states=st))
        return paths
