"""
The map planner as it was before the map-speed work (issue 20 §4, 4b00586), frozen.

``MapPlanner`` (one scipy Dijkstra per weight, bounded by the cheapest path found so far) and
``densify``, copied unchanged, so that ``benchmarks/bench_map.py`` can time today's planner
against the current one on the same inputs and the tests can check that both find paths of the
same cost. Do not optimise this file.
"""


from __future__ import annotations

import math
import multiprocessing
from typing import Optional

import numpy as np
from pref_learning_ros.core.model import check_weights, Path, Sense
from pref_learning_ros.environments.map.lattice import MapLattice
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra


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
        self.goal_states = np.array([lattice.state(gi, gj, h) for h in range(lattice.headings)])
        self.dim = lattice.dim
        self.feature_names = lattice.feature_names
        ones = self._graph(np.ones(lattice.n_edges))
        hops = dijkstra(ones, indices=self.start, unweighted=True)
        if not np.any(np.isfinite(hops[self.goal_states])):
            raise ValueError(f'goal ({goal[0]:.3f}, {goal[1]:.3f}) cannot be reached from start '
                             f'({start[0]:.3f}, {start[1]:.3f}) by a robot of radius '
                             f'{lattice.robot_radius} m')

    def _graph(self, data: np.ndarray) -> csr_matrix:
        lat = self.lattice
        return csr_matrix((data, lat.indices, lat.indptr), shape=(lat.n_states, lat.n_states))

    def optimal_path(self, weights: np.ndarray) -> Path:
        """Plan the minimum-cost path for one weight vector."""
        return self.optimal_paths(np.atleast_2d(check_weights(weights, self.dim)))[0]

    def optimal_paths(self, weights: np.ndarray, jobs: Optional[int] = None) -> list[Path]:
        """Minimum-cost paths for each row of ``weights`` (``jobs`` processes, default own)."""
        w = np.atleast_2d(check_weights(weights, self.dim))
        self._check_positive(w)
        jobs = max(1, min(self.jobs if jobs is None else int(jobs), w.shape[0]))
        if jobs == 1:
            chains = self._chains(w)
        else:
            global _FORKED
            _FORKED = self
            parts = np.array_split(np.arange(w.shape[0]), jobs)
            with multiprocessing.get_context('fork').Pool(jobs) as pool:
                done = pool.map(_forked_chains, [w[p] for p in parts])
            _FORKED = None
            chains = [c for part in done for c in part]
        return [self._path(st) for st in chains]

    def _check_positive(self, w: np.ndarray) -> None:
        """Raise unless every edge costs > 0 under every weight row (Dijkstra needs it)."""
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
        graph = self._graph(np.ones(self.lattice.n_edges))
        feats_t = self.lattice.edge_features.T
        for k, row in enumerate(w):
            if k % 16 == 0:                                     # costs of 16 weights per pass
                costs = w[k:k + 16] @ feats_t                  # (≤16, E), rows contiguous
            bound = min((float(f @ row) for f in found), default=np.inf)
            graph.data = costs[k % 16]                          # same structure, new costs
            st = self.states_for(graph, bound)
            found.append(self._features(st))
            out.append(st)
        return out

    def _features(self, st: np.ndarray) -> np.ndarray:
        eids = self.lattice.edge_ids(st[:-1], st[1:])
        return self.lattice.edge_features[eids].sum(axis=0)

    def states_for(self, graph: csr_matrix, bound: float = np.inf) -> np.ndarray:
        """Return the optimal state sequence on a costed graph (``bound``: a path's cost)."""
        limit = bound * (1.0 + 1e-9) + 1e-12 if np.isfinite(bound) else np.inf
        dist, pred = dijkstra(graph, indices=self.start, return_predecessors=True, limit=limit)
        cur = int(self.goal_states[np.argmin(dist[self.goal_states])])
        chain = [cur]
        while cur != self.start:
            cur = int(pred[cur])
            chain.append(cur)
        return np.array(chain[::-1], dtype=np.int64)

    def _path(self, st: np.ndarray) -> Path:
        lat = self.lattice
        eids = lat.edge_ids(st[:-1], st[1:])
        feats = lat.edge_features[eids].sum(axis=0)
        times = np.concatenate([[0.0], np.cumsum(lat.edge_features[eids, -1])])
        poses, pose_t = densify(lat, st, times, self.path_spacing)
        return Path(poses=poses, features=feats, times=pose_t, states=st)


_FORKED: Optional[MapPlanner] = None      # the planner a forked worker inherits


def _forked_chains(w: np.ndarray) -> list[np.ndarray]:
    assert _FORKED is not None
    return _FORKED._chains(w)


def densify(lat: MapLattice, states: np.ndarray, times: np.ndarray, spacing: float,
            ) -> tuple[np.ndarray, np.ndarray]:
    """Map-frame poses ``(x, y, yaw)`` every ``spacing`` m along a state path, and their times."""
    node = states // lat.headings
    local = lat.node_local(states)
    keep = np.concatenate([[True], node[1:] != node[:-1]])     # first state at each node
    last = np.concatenate([node[1:] != node[:-1], [True]])     # last state at each node
    pts, t_arrive, t_leave = local[keep], times[keep], times[last]
    yaw_end = lat.yaws[states[-1] % lat.headings]
    out_xy: list[np.ndarray] = []
    out_yaw: list[np.ndarray] = []
    out_t: list[np.ndarray] = []
    for k in range(len(pts) - 1):
        d = pts[k + 1] - pts[k]
        length = float(np.hypot(*d))
        n = max(1, math.ceil(length / spacing - 1e-9))
        s = np.arange(n) / n
        out_xy.append(pts[k] + s[:, None] * d)
        out_yaw.append(np.full(n, math.atan2(d[1], d[0])))
        out_t.append(t_leave[k] + s * (t_arrive[k + 1] - t_leave[k]))
    out_xy.append(pts[-1:])
    out_yaw.append(np.array([yaw_end if len(pts) == 1 else out_yaw[-1][-1]]))
    out_t.append(np.array([t_arrive[-1]]))
    xy = np.concatenate(out_xy)
    x, y = lat.grid.local_to_world(xy[:, 0], xy[:, 1])
    yaw = np.remainder(np.concatenate(out_yaw) + lat.grid.origin[2] + math.pi,
                       2 * math.pi) - math.pi
    return np.column_stack([x, y, yaw]), np.concatenate(out_t)


def plan_cost(path: Path, weights: np.ndarray) -> float:
    """Cost ``φ(P)·w`` of a path (convenience for the mask check and the tests)."""
    return float(np.asarray(path.features) @ np.asarray(weights, float))
