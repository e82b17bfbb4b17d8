"""The map planner's A*: an admissible heuristic for every weight, the same costs as before."""

from map_helpers import warehouse_pixels, write_map
import numpy as np
from pref_learning_ros.environments.map.lattice import MapLattice
from pref_learning_ros.environments.map.mapfile import load_map_yaml
from pref_learning_ros.environments.map.planner import MapPlanner
from pref_learning_ros.environments.map.search import kernel, search
from pref_learning_ros.environments.map.zones import zones_from_polygons
import previous_map_planner
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra


@pytest.fixture(params=[8, 16])
def planner(request, tmp_path):
    g = load_map_yaml(write_map(tmp_path, 'wh', warehouse_pixels(), origin=(1.0, -2.0, 0.3)))
    x, y = g.local_to_world(np.array([0.1, 1.5, 1.5, 0.1]), np.array([0.1, 0.1, 1.9, 1.9]))
    zones = [{'name': 'left', 'points': np.column_stack([x, y]).tolist()}]
    zone_of, names = zones_from_polygons(g, zones, 'test')
    lat = MapLattice(g, zone_of, names, 0.1, 0.12, request.param, speed=0.5, rotation_time=3.0)
    s, e = g.local_to_world(0.25, 0.25), g.local_to_world(2.75, 1.75)
    return MapPlanner(lat, (float(s[0]), float(s[1]), 2.0), (float(e[0]), float(e[1])))


def weights(rng, n):
    """Weights with every edge cost > 0 at speed 0.5 (w_zone > -2 w_time), zones of both signs."""
    wt = rng.uniform(0.2, 1.0, n)
    return np.column_stack([rng.uniform(-1.9, 3.0, n) * wt, wt])


def exact_cost_to_go(planner, w):
    """Every state's least cost to the goal node (scipy Dijkstra on the reversed graph)."""
    lat = planner.lattice
    graph = csr_matrix((lat.edge_features @ w, lat.indices, lat.indptr),
                       shape=(lat.n_states, lat.n_states))
    return dijkstra(graph.T.tocsr(), indices=planner.goal_states, min_only=True)


def test_the_heuristic_never_overestimates_and_is_consistent(planner):
    lat = planner.lattice
    for w in weights(np.random.default_rng(3), 6):
        cost = lat.edge_costs(w)
        assert np.allclose(cost, lat.edge_features @ w, rtol=1e-12)
        h = planner.heuristic(w, cost)
        exact = exact_cost_to_go(planner, w)
        reach = np.isfinite(exact)
        assert np.all(h[reach] <= exact[reach])
        assert np.all(h[planner.goal_states] == 0.0)
        assert h[planner.start] > 0.5 * exact[planner.start]      # and it is informative
        ok = np.isfinite(h[lat.edge_src]) & np.isfinite(h[lat.edge_dst])
        assert np.all(h[lat.edge_src][ok] <= cost[ok] + h[lat.edge_dst][ok])


def test_a_star_costs_equal_dijkstra_and_the_previous_planner(planner):
    lat = planner.lattice
    before = previous_map_planner.MapPlanner(lat, lat.grid.local_to_world(0.25, 0.25) + (2.0,),
                                             lat.grid.local_to_world(2.75, 1.75))
    w = weights(np.random.default_rng(4), 12)
    new, old = planner.optimal_paths(w), before.optimal_paths(w)
    for row, a, b in zip(w, new, old):
        best = exact_cost_to_go(planner, row)[planner.start]
        assert a.features @ row == pytest.approx(best, rel=1e-12)
        assert a.features @ row == pytest.approx(b.features @ row, rel=1e-12)
        eids = lat.edge_ids(a.states[:-1], a.states[1:])        # a real walk of the lattice
        assert np.allclose(lat.edge_features[eids].sum(axis=0), a.features)


def test_compiled_and_python_searches_agree(planner):
    if kernel().__name__ == '_search':
        pytest.skip('numba is not available: only the Python loop runs')
    lat = planner.lattice
    for w in weights(np.random.default_rng(5), 3):
        cost = lat.edge_costs(w)
        h = planner.heuristic(w, cost, compiled=False)
        assert np.array_equal(h, planner.heuristic(w, cost))
        runs = [search(lat.indptr, lat.indices, cost, h, np.array([planner.start]),
                       planner.goal_node, lat.headings, compiled=c) for c in (True, False)]
        assert runs[0][2] == runs[1][2] >= 0
        assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


def test_a_bound_below_the_optimum_is_refused_not_answered_wrongly(planner):
    w = np.array([0.5, 1.0])
    best = planner.optimal_path(w).features @ w
    assert planner.states_for(w, bound=best).size > 1           # the optimum's own cost: found
    with pytest.raises(ValueError, match='bound'):
        planner.states_for(w, bound=0.5 * best)


def test_equal_state_sequences_share_one_dense_path(planner):
    w = np.tile([0.5, 1.0], (3, 1))
    paths = planner.optimal_paths(w)
    assert paths[0] is paths[1] is paths[2]
