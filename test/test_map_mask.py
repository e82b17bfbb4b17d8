"""The preference mask: its conversion, and a plain grid planner on it agrees with the lattice."""

import heapq
import math

from map_helpers import warehouse_pixels, write_map
import numpy as np
from pref_learning_ros.environments.map.lattice import MapLattice
from pref_learning_ros.environments.map.mapfile import load_map_yaml
from pref_learning_ros.environments.map.mask import (cost_rates, mask_costs_from, PlannerCosts,
                                                     preference_mask, rates_from_mask,
                                                     saturated_share)
from pref_learning_ros.environments.map.planner import MapPlanner
from pref_learning_ros.environments.map.zones import zones_from_polygons
from pref_learning_ros.errors import ScenarioError
import pytest


def plain_dijkstra(rate: np.ndarray, res: float, start: tuple, goal: tuple) -> list:
    """8-connected Dijkstra over cells; a step costs its length times the mean of both rates."""
    h, w = rate.shape
    dist = {start: 0.0}
    prev = {}
    heap = [(0.0, start)]
    while heap:
        d, c = heapq.heappop(heap)
        if c == goal:
            break
        if d > dist[c]:
            continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                n = (c[0] + dx, c[1] + dy)
                if not ((dx or dy) and 0 <= n[0] < w and 0 <= n[1] < h):
                    continue
                if np.isfinite(rate[n[1], n[0]]):
                    mean = 0.5 * (rate[c[1], c[0]] + rate[n[1], n[0]])
                    nd = d + res * math.hypot(dx, dy) * mean
                    if nd < dist.get(n, math.inf):
                        dist[n], prev[n] = nd, c
                        heapq.heappush(heap, (nd, n))
    path = [goal]
    while path[-1] != start:
        path.append(prev[path[-1]])
    return path[::-1]


def make_facility(tmp_path, planning_resolution: float = 0.1) -> MapLattice:
    g = load_map_yaml(write_map(tmp_path, 'wh', warehouse_pixels(81, 51), origin=(1.0, 2.0, 0.4)))
    sq = [[0.1, 0.1], [2.0, 0.1], [2.0, 1.2], [0.1, 1.2]]
    zones = [{'name': 'slow', 'points': sq},
             {'name': 'lane', 'points': [[2.1, 0.1], [3.9, 0.1], [3.9, 0.6], [2.1, 0.6]]},
             {'name': 'top', 'points': [[0.1, 1.9], [3.9, 1.9], [3.9, 2.4], [0.1, 2.4]]}]
    local = [{'name': z['name'], 'points': np.column_stack(g.local_to_world(
        *np.array(z['points']).T)).tolist()} for z in zones]
    zone_of, names = zones_from_polygons(g, local, 'test')
    return MapLattice(g, zone_of, names, planning_resolution, 0.1, 8, speed=0.5,
                      rotation_time=0.5)


@pytest.fixture
def facility(tmp_path):
    return make_facility(tmp_path)


def test_mask_is_zero_at_the_cheapest_rate_and_grows_with_how_much_dearer(facility):
    w = np.array([1.0, -1.2, 0.5, 1.0])           # rates: slow 3.0, lane 0.8, top 2.5, else 2.0
    mask, low = preference_mask(facility, w)
    rate = cost_rates(facility, w)
    ok = np.isfinite(rate)
    assert low == pytest.approx(0.8)
    zone = facility.zone_of
    # NavFn: a step costs 50 + 0.8 c, so c = 62.5 (rate / 0.8 - 1) and the mask is c / 2.54
    for k, expect in ((1, 0), (-1, 37), (2, 52), (0, 68)):
        assert set(np.unique(mask[ok & (zone == k)])) == {expect}
    assert np.all(mask[facility.unsafe] == -1) and np.all(mask[~facility.unsafe] >= 0)
    back = rates_from_mask(mask, low)              # what NavFn charges, in learned units
    assert np.allclose(back[ok], rate[ok], atol=low * 0.016 * 1.3)
    smac = PlannerCosts('smac_2d')                 # 1 + 2 c / 252: 3x is the most it can say
    assert smac.max_ratio == pytest.approx(1 + 2 * 251 / 252)
    m2, _ = preference_mask(facility, w, smac)
    dear = ok & ((zone == 0) | (zone == 2))     # 3.75x and 3.125x are beyond it, 2.5x is not
    s = (smac.max_ratio - 1) / 2.75              # so every extra shrinks alike, the top to 99
    for k, extra in ((0, 2.75), (2, 2.125), (-1, 1.5), (1, 0.0)):
        assert set(np.unique(m2[ok & (zone == k)])) == {round(126 * extra * s / 2.54)}
    assert saturated_share(facility, w, smac) == pytest.approx(dear.sum() / ok.sum())
    assert saturated_share(facility, w) == 0.0
    theta = PlannerCosts('theta_star')             # quadratic: c = 252 sqrt(extra / 2)
    m3, _ = preference_mask(facility, w, theta)
    s = (theta.max_ratio - 1) / 2.75               # 1 + 2 (251 / 252)^2 is its most
    assert set(np.unique(m3[ok & (zone == -1)])) == {round(252 * np.sqrt(1.5 * s / 2) / 2.54)}
    with pytest.raises(ValueError, match='non-positive'):
        preference_mask(facility, np.array([-3.0, 0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match='4 entries'):
        preference_mask(facility, np.ones(3))


def test_mask_costs_from_a_scenario_block():
    assert mask_costs_from(None, 's') == PlannerCosts()
    c = mask_costs_from({'planner': 'smac_hybrid', 'cost_penalty': 3.0}, 's')
    assert c.extra(252) == pytest.approx(3.0 / (1 - 0.015))
    with pytest.raises(ScenarioError, match='s: preference_mask.planner must be one of'):
        mask_costs_from({'planner': 'dwb'}, 's')
    with pytest.raises(ScenarioError, match='cost_penalty must be > 0'):
        mask_costs_from({'planner': 'smac_2d', 'cost_penalty': -1}, 's')
    with pytest.raises(ScenarioError, match='takes'):
        mask_costs_from({'neutral': 3}, 's')


@pytest.mark.parametrize('planning_resolution', [0.05, 0.1])
@pytest.mark.parametrize('w, two_sided', [([1.0, -1.2, 0.5, 1.0], True),
                                          ([-1.5, 2.0, -0.5, 1.0], True),
                                          ([0.0, 0.0, -1.7, 1.0], False)])
def test_plain_planner_on_the_mask_is_within_5_percent_of_preferred_plan(tmp_path, w,
                                                                         two_sided,
                                                                         planning_resolution):
    """
    Check the mask read back and planned on in 8-connected cells against ``preferred_plan``.

    The plain planner works at map resolution (0.05 m). With the lattice planning at the same
    resolution the two agree to 5 % both ways in every case (measured: within 1.5 %). With the
    lattice at 0.1 m the plain planner may find a *cheaper* path, never a dearer one: in the
    third case (a strongly preferred 0.5 m-wide zone) it is 8 % cheaper, a gap of the lattice's
    resolution (it is 0.15 % at 0.05 m), not of the mask.
    """
    facility = make_facility(tmp_path, planning_resolution)
    two_sided = two_sided or np.isclose(planning_resolution, facility.grid.resolution)
    w = np.array(w)
    g = facility.grid
    sx, sy = g.local_to_world(0.35, 0.35)
    gx, gy = g.local_to_world(3.65, 2.15)
    plan = MapPlanner(facility, (float(sx), float(sy), 0.0), (float(gx), float(gy)))
    preferred = plan.optimal_path(w)
    mask, low = preference_mask(facility, w)
    rate = rates_from_mask(mask, low)                         # what NavFn charges per metre
    cells = plain_dijkstra(rate, g.resolution, tuple(int(c) for c in g.world_to_cell(sx, sy)),
                           tuple(int(c) for c in g.world_to_cell(gx, gy)))
    true_rate = cost_rates(facility, w)
    c = np.array(cells)
    step = g.resolution * np.hypot(*np.diff(c, axis=0).T)
    plain_cost = float(np.sum(step * 0.5 * (true_rate[c[:-1, 1], c[:-1, 0]]
                                            + true_rate[c[1:, 1], c[1:, 0]])))
    # the mask prices metres, not turns in place: compare the driving part of preferred_plan
    length = float(np.sum(np.hypot(*np.diff(preferred.poses[:, :2], axis=0).T)))
    lattice_cost = float(preferred.features[:-1] @ w[:-1] + length / facility.speed * w[-1])
    assert preferred.features @ w > lattice_cost             # the turns really were left out
    assert plain_cost <= 1.05 * lattice_cost
    if two_sided:
        assert plain_cost == pytest.approx(lattice_cost, rel=0.05)
    else:
        assert plain_cost < 0.95 * lattice_cost          # the known, finer-resolution gap
