"""A map scenario drawn for the operator: the map downsampled, zones as named rectangles."""

from map_helpers import NAV2_RES, nav2_warehouse, nav2_warehouse_scenario, NAV2_ZONES
import numpy as np
from pref_learning_ros.display.render import render_query
from pref_learning_ros.display.scene import scene_of
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.environments.map.drawing import drawable_grid, zone_rects
from pref_learning_ros.environments.map.mapfile import GridMap
import pytest


@pytest.fixture(scope='module')
def warehouse():
    values, zone = nav2_warehouse()
    return GridMap(values, NAV2_RES, (-5.0, -3.0, 0.0)), zone


def test_the_drawn_map_is_small_and_keeps_racks_walls_and_aisles(warehouse):
    grid, _ = warehouse
    cells, res, origin = drawable_grid(grid, max_cells=64)
    assert max(cells.shape) <= 64 and res == pytest.approx(NAV2_RES * 27)
    assert origin == (-5.0, -3.0)
    assert set(np.unique(cells)) <= {-1, 0, 100}
    assert np.all(cells[0] == 100) and np.all(cells[:, 0] == 100)      # the outer walls
    row = cells[int(round((8.0 + 3.0 - (-3.0) - 3.0) / res))]          # across the racks
    runs = np.flatnonzero(np.diff((row[12:58] == 100).astype(int)) == 1)
    assert len(runs) >= 6                                              # the rack rows
    assert np.any(cells == -1)                                         # the unmapped corner


def test_zone_rectangles_name_every_zone_and_cover_about_its_area(warehouse):
    grid, zone = warehouse
    rects = zone_rects(grid, zone, NAV2_ZONES)
    assert {r['name'] for r in rects} == set(NAV2_ZONES)
    assert len(rects) < 40                                             # few labels, not runs
    for k, name in enumerate(NAV2_ZONES):
        area = sum((r['rect'][2] - r['rect'][0]) * (r['rect'][3] - r['rect'][1])
                   for r in rects if r['name'] == name)
        true = np.count_nonzero(zone == k) * NAV2_RES ** 2
        assert 0.6 * true < area < 1.6 * true, name


def test_a_map_scenario_has_a_scene_and_renders_a_query(tmp_path):
    scen = load_scenario(nav2_warehouse_scenario(tmp_path, bank_size=4))
    scene = scene_of(scen)
    assert scene['bounds'][0] == pytest.approx(-5.0) and scene['obstacles']
    assert {z['name'] for z in scene['zones']} == set(NAV2_ZONES)
    assert scene['start'][:2] == list(scen.start_goal_pairs[0].start[:2])
    planner = scen.planner(0)
    a = planner.optimal_path(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]))
    b = planner.optimal_path(np.array([0.0, 0.0, -0.8, 0.0, 0.0, 0.0, 1.0]))
    out = render_query(scen, a, b, str(tmp_path / 'q.png'))
    assert (tmp_path / 'q.png').stat().st_size > 10_000 and out.endswith('q.png')
