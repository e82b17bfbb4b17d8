"""
The preference mask through Nav2's own cost composition, planned on by each planner's cost.

Static layer + inflation layer (the user's radius and decay) + the keepout filter's max, then
NavFn-, Smac 2D- and Theta*-like planners on the result (``nav2_reference``). Small cases here;
``scripts/mask_cost_check.py`` prints the full distribution quoted in docs/map.md.
"""

from mask_check import aisles_map, check_case, facility_map, MapCase
from nav2_reference import (absolute_mask, base_costmap, clearance, Inflation, plan_cells,
                            with_keepout)
import numpy as np
from pref_learning_ros.environments.map.loader import cone_space
from pref_learning_ros.environments.map.mask import PlannerCosts, preference_mask
import pytest

PLANNERS = ('navfn', 'smac_2d', 'theta_star')


@pytest.fixture(scope='module')
def cases(tmp_path_factory):
    from test_map_mask import make_facility
    small = make_facility(tmp_path_factory.mktemp('small'), 0.1)
    g = small.grid
    pair = (tuple(float(c) for c in g.local_to_world(0.35, 0.35)) + (0.0,),
            tuple(float(c) for c in g.local_to_world(3.65, 2.15)))
    return [MapCase('small', small, [pair], Inflation(0.1, 0.3, 5.0)),
            aisles_map(tmp_path_factory.mktemp('aisles'), racks=3, length=4.0),
            facility_map()]


def _cells(case, pair=0):
    g = case.lattice.grid
    return tuple(tuple(int(c) for c in g.world_to_cell(*xy[:2])) for xy in case.pairs[pair])


@pytest.mark.parametrize('planner', PLANNERS)
def test_equal_zones_keep_the_inflation_clearance_the_old_mask_did_not(cases, planner):
    """(a) With every zone equal the mask is 0: Nav2 plans exactly as with no mask at all."""
    lost = []
    for case in cases:
        lat, (s, t) = case.lattice, _cells(case)
        w = np.zeros(lat.dim)
        w[-1] = 1.0                                   # zones all equal: time only
        mask, _ = preference_mask(lat, w, PlannerCosts(planner))
        assert set(np.unique(mask)) == {-1, 0}
        base = base_costmap(lat.grid.blocked, lat.grid.resolution, case.inflation)
        assert np.array_equal(with_keepout(base, mask), base)
        plain = plan_cells(base, s, t, planner)
        assert np.array_equal(plan_cells(with_keepout(base, mask), s, t, planner), plain)
        rate = np.full(lat.unsafe.shape, w[-1] / lat.speed)
        old = plan_cells(with_keepout(base, absolute_mask(rate, ~lat.unsafe)), s, t, planner)
        d = clearance(lat.grid.blocked, lat.grid.resolution)
        lost.append(d[old[:, 1], old[:, 0]].min() < d[plain[:, 1], plain[:, 0]].min())
    assert all(lost)           # the previous encoding (cost 251 everywhere) hugged the walls


def test_mask_costs_follow_preferred_plan_within_5_percent(cases):
    """(b) Under the learned weights Nav2's path costs about what ``preferred_plan`` costs."""
    rng = np.random.default_rng(7)
    rels, sat = [], []
    for case in cases:
        lat = case.lattice
        g = lat.grid
        base = base_costmap(g.blocked, g.resolution, case.inflation)
        weights = cone_space(lat.dim, lat.speed, None, case.name).sample(rng, 3)
        s, t = _cells(case)
        for planner in PLANNERS:
            plain = plan_cells(base, s, t, planner)
            for w in weights:
                r = check_case(case, 0, w, planner, base, plain)
                assert r.same_as_base   # (a) wherever the mask is 0 the costmap is Nav2's own
                rels.append(r.rel)
                sat.append(r.saturated > 0)
    rels, sat = np.array(rels), np.array(sat)
    assert rels.size == 27 and 0 < sat.sum() < 27
    assert np.median(np.abs(rels)) <= 0.02
    assert np.all(rels[~sat] <= 0.05)              # in the planner's range: at most 5 % dearer
    assert np.mean(np.abs(rels[~sat]) <= 0.05) >= 0.9
    # beyond it (shrunk preferences) the path may cost more: measured up to +12.6 % here
    assert rels.max() <= 0.15
