"""
Exact minimum-cost paths on a ``MapLattice`` between one start pose and one goal position.

Each weight vector gives edge costs ``φ_e·w``. One A* search from the start state
(``search.py``, compiled) stops when the first state of the goal node leaves the queue, so it
finds the cheapest state of the goal node over every heading. Its heuristic is admissible and
consistent for *every* weight vector: with ``T(s)``, the least time from state ``s`` to the
goal (one backward search per planner, weight-free) and ``k_w``, the least cost per second of
any edge under ``w`` (exact over the lattice's few hundred distinct feature rows), every path
from ``s`` costs at least ``k_w · T(s)``; ``k_w <= 0`` (possible outside the cone) falls back
to Dijkstra. When many weights are planned, the cheapest already-found path under the new
weights bounds the search (``limit``): every state of the optimal path lies within that cost.
``jobs > 1`` splits the weights over threads (the compiled search releases the GIL). The
lattice path is then written out in map metres, once per distinct state sequence: consecutive
states at one node (turns in place) collapse into one pose, and straight runs are resampled
every ``path_spacing`` metres, each pose facing its direction of travel.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
import math
from typing import Optional

import numpy as np
from pref_learning_ros.core.model import check_weights, Path, Sense
from pref_learning_ros.environments.map.lattice import MapLattice
from pref_learning_ros.environments.map.search import search


class MapPlanner:
    """Optimal paths from a start pose ``(x, y, yaw)`` to a goal ``(x, y)``, map frame."""

    sense = Sense.COST
    batch_exact = False       # batched edge costs may round otherwise (``base.Planner``)

    def __init__(self, lattice: MapLattice, start: tuple[float, float, float],
                 goal: tuple[float, float], path_spacing: float = 0.05, jobs: int = 1):
        if not path_spacing > 0:
            raise ValueError(f'path_spacing must be > 0, got {path_spacing}')
        self.lattice = lattice
        self.path_spacing = float(path_spacing)
        self.jobs = int(jobs)
        try:
            si, sj = lattice.snap(start[0], start[1])
        except ValueError as exc:
            raise ValueError(f'start: {exc}') from None
        try:
            gi, gj = lattice.snap(goal[0], goal[1])
        except ValueError as exc:
            raise ValueError(f'goal: {exc}') from None
        self.start = lattice.state(si, sj, lattice.nearest_heading(start[2]))
        self.goal_node = int(lattice.node_index[gj, gi])
        self.goal_states = self.goal_node * lattice.headings + np.arange(lattice.headings)
        self.dim = lattice.dim
        self.feature_names = lattice.feature_names
        self.start_node = self.start // lattice.headings
        self._paths: dict[bytes, Path] = {}       # state sequence -> its dense path
        self.turning = lattice.turning_to(self.goal_node)   # the heuristic's turn part
        if not np.isfinite(self.turning[self.start]):
            raise ValueError(f'goal ({goal[0]:.3f}, {goal[1]:.3f}) cannot be reached from start '
                             f'({start[0]:.3f}, {start[1]:.3f}) by a robot of radius '
                             f'{lattice.robot_radius} m')

    def optimal_path(self, weights: np.ndarray) -> Path:
        """Plan the minimum-cost path for one weight vector."""
        return self.optimal_paths(np.atleast_2d(check_weights(weights, self.dim)))[0]

    def optimal_paths(self, weights: np.ndarray, jobs: Optional[int] = None) -> list[Path]:
        """Minimum-cost paths for each row of ``weights`` (``jobs`` threads, default own)."""
        w = np.atleast_2d(check_weights(weights, self.dim))
        self._check_positive(w)
        jobs = max(1, min(self.jobs if jobs is None else int(jobs), w.shape[0]))
        if jobs == 1:
            chains = self._chains(w)
        else:
            parts = np.array_split(np.arange(w.shape[0]), jobs)
            with ThreadPoolExecutor(jobs) as pool:
                done = list(pool.map(self._chains, [w[p] for p in parts]))
            chains = [c for part in done for c in part]
        return [self._path(st) for st in chains]

    def _check_positive(self, w: np.ndarray) -> None:
        """Raise unless every edge costs > 0 under every weight row (the search needs it)."""
        # exact: the edges' distinct feature rows (a few hundred) stand for all of them, and
        # the check runs before any planning, so bad input plans nothing
        low = np.min(self.lattice.distinct_features @ w.T, axis=0)
        if np.any(low <= 0.0):
            bad = int(np.nonzero(low <= 0.0)[0][0])
            raise ValueError(f'weights row {bad} gives a non-positive edge cost: the weights '
                             'lie outside the admissible set of this scenario')

    def _chains(self, w: np.ndarray) -> list[np.ndarray]:
        found: list[np.ndarray] = []
        out = []
        for row in w:
            bound = min((float(f @ row) for f in found), default=np.inf)
            st = self.states_for(row, bound)
            found.append(self._features(st))
            out.append(st)
        return out

    def _features(self, st: np.ndarray) -> np.ndarray:
        eids = self.lattice.edge_ids(st[:-1], st[1:])
        return self.lattice.edge_features[eids].sum(axis=0)

    def states_for(self, w: np.ndarray, bound: float = np.inf, compiled: bool = True
                   ) -> np.ndarray:
        """Return the optimal state sequence for weights ``w`` (``bound``: a path's cost)."""
        lat = self.lattice
        limit = bound * (1.0 + 1e-9) + 1e-12 if np.isfinite(bound) else np.inf
        cost = lat.edge_costs(w)
        h = self.heuristic(w, cost, compiled)
        _, pred, cur = search(lat.indptr, lat.indices, cost, h, np.array([self.start]),
                              self.goal_node, lat.headings, limit, compiled)
        if cur < 0:
            raise ValueError('no path within the bound: the bound was not a path cost')
        chain = [cur]
        while cur != self.start:
            cur = int(pred[cur])
            chain.append(cur)
        return np.array(chain[::-1], dtype=np.int64)

    def heuristic(self, w: np.ndarray, cost: np.ndarray, compiled: bool = True) -> np.ndarray:
        """
        Return A*'s heuristic per state for weights ``w`` (edge costs ``cost``): consistent.

        A path's cost is its forward moves' cost plus its turns' cost, two disjoint sets of
        edges. ``D(n)``, the least forward cost from node ``n`` to the goal node with turns free
        (one search of the node graph, stopped once the start node is settled at
        ``R = D(start)``), bounds the first for every state at ``n``, and so does ``min(D, R)``
        (unsettled nodes have ``D >= R``); ``w_time`` times the least turning time to the goal
        (``self.turning``, weight-free) bounds the second. Each part is consistent on its own
        edges, so their sum is consistent and A* stays exact; a hair below it keeps rounding
        on the safe side.
        """
        lat = self.lattice
        ptr, src, eids = lat.node_graph
        d, _, _ = search(ptr, src, cost[eids], np.zeros(ptr.size - 1),
                         np.array([self.goal_node]), self.start_node, 1, np.inf, compiled)
        d = np.repeat(np.minimum(d, d[self.start_node]), lat.headings)
        return (d + max(float(w[-1]), 0.0) * self.turning) * (1.0 - 1e-9)

    def _path(self, st: np.ndarray) -> Path:
        key = st.tobytes()
        path = self._paths.get(key)
        if path is None:
            lat = self.lattice
            eids = lat.edge_ids(st[:-1], st[1:])
            feats = lat.edge_features[eids].sum(axis=0)
            times = np.concatenate([[0.0], np.cumsum(lat.edge_features[eids, -1])])
            poses, pose_t = densify(lat, st, times, self.path_spacing)
            path = self._paths[key] = Path(poses=poses, features=feats, times=pose_t, states=st)
        return path


def densify(lat: MapLattice, states: np.ndarray, times: np.ndarray, spacing: float,
            ) -> tuple[np.ndarray, np.ndarray]:
    """Map-frame poses ``(x, y, yaw)`` every ``spacing`` m along a state path, and their times."""
    node = states // lat.headings
    local = lat.node_local(states)
    keep = np.concatenate([[True], node[1:] != node[:-1]])     # first state at each node
    last = np.concatenate([node[1:] != node[:-1], [True]])     # last state at each node
    pts, t_arrive, t_leave = local[keep], times[keep], times[last]
    yaw_end = lat.yaws[states[-1] % lat.headings]
    d = pts[1:] - pts[:-1]                                     # one segment per node step
    n = np.maximum(1, np.ceil(np.hypot(d[:, 0], d[:, 1]) / spacing - 1e-9)).astype(np.int64)
    seg = np.repeat(np.arange(len(d)), n)
    first = np.concatenate([[0], np.cumsum(n)[:-1]])
    s = (np.arange(seg.size) - first[seg]) / n[seg]
    xy = np.concatenate([pts[seg] + s[:, None] * d[seg], pts[-1:]])
    seg_yaw = np.arctan2(d[:, 1], d[:, 0])
    yaw = np.concatenate([seg_yaw[seg], [yaw_end if len(pts) == 1 else seg_yaw[-1]]])
    t = np.concatenate([t_leave[:-1][seg] + s * (t_arrive[1:] - t_leave[:-1])[seg],
                        [t_arrive[-1]]])
    x, y = lat.grid.local_to_world(xy[:, 0], xy[:, 1])
    yaw = np.remainder(yaw + lat.grid.origin[2] + math.pi, 2 * math.pi) - math.pi
    return np.column_stack([x, y, yaw]), t


def plan_cost(path: Path, weights: np.ndarray) -> float:
    """Cost ``φ(P)·w`` of a path (convenience for the mask check and the tests)."""
    return float(np.asarray(path.features) @ np.asarray(weights, float))
