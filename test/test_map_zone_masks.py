"""Zones from Nav2 filter masks as their users serve them, polygons over many areas, live maps."""

from pathlib import Path

from map_helpers import warehouse_pixels, write_map
import numpy as np
from pref_learning_ros.environments.loading import load_scenario
from pref_learning_ros.environments.map.loader import map_scenario_from_dict
from pref_learning_ros.environments.map.mapfile import GridMap, load_map_yaml
from pref_learning_ros.errors import ScenarioError
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _speed_mask(tmp_path):
    """Return a tutorial-style speed mask: scale mode, grey areas, the map's walls in black."""
    px = np.full((41, 61), 255, np.uint8)
    px[2:6, 2:12] = 127                                # mask 50 -> limit 50 %, two areas
    px[30:38, 50:58] = 127
    px[30:38, 2:12] = 204                              # mask 20 -> limit 80 %
    walls = warehouse_pixels() == 0
    px[walls] = 0                                      # black walls: mask 100, not free
    return write_map(tmp_path, 'speed', px, mode='scale', occupied_thresh=1.0, free_thresh=0.0)


def _scenario(tmp_path, zones, **extra):
    data = {'name': 't', 'environment': 'map',
            'map': str(write_map(tmp_path, 'm', warehouse_pixels())), 'zones': zones,
            'planning': {'planning_resolution': 0.1, 'robot_radius': 0.05},
            'start_goal_pairs': [{'start': [0.3, 0.3, 0.0], 'goal': [2.7, 1.7]}]}
    data.update(extra)
    return map_scenario_from_dict(data, str(tmp_path / 'scen.yaml'))


FILTER = {'type': 'speed_percent', 'base': 100.0, 'multiplier': -1.0}


def test_a_speed_mask_names_zones_by_speed_limit_and_ignores_its_walls(tmp_path):
    mask = _speed_mask(tmp_path)
    scen = _scenario(tmp_path, {'mask': str(mask), 'filter': FILTER,
                                'filter_values': {50: {'name': 'slow', 'label': 'Slow (50 %)'},
                                                  80: 'medium'}})
    assert scen.zone_names == ('slow', 'medium') and scen.labels == ('Slow (50 %)', 'medium')
    free = ~scen.grid.blocked
    assert ((scen.zone_of == 0) & free).sum() == 4 * 10 + 8 * 8        # two areas, one zone
    assert ((scen.zone_of == 1) & free).sum() == 8 * 10
    by_value = _scenario(tmp_path, {'mask': str(mask), 'values': {50: 'slow', 20: 'medium'}})
    assert np.array_equal(by_value.zone_of, scen.zone_of)
    ranges = _scenario(tmp_path, {'mask': str(mask), 'filter': FILTER, 'ranges': [
        {'name': 'slow', 'filter': [40, 60]}, {'name': 'medium', 'mask': [15, 25]}]})
    assert np.array_equal(ranges.zone_of, scen.zone_of)


def test_mask_refusals_name_the_file_the_value_and_the_zone(tmp_path):
    mask = str(_speed_mask(tmp_path))
    with pytest.raises(ScenarioError, match=r'speed.yaml: free cells .* mask values \[20\] that '
                                            r'no zone names \(mask value 20 is filter value 80'):
        _scenario(tmp_path, {'mask': mask, 'filter': FILTER, 'filter_values': {50: 'slow'}})
    with pytest.raises(ScenarioError, match=r'values\[204\]: zone mask value 204 must be an '
                                            r'integer in 1..100.*scale mode a pixel of 204 reads '
                                            r'as 20'):
        _scenario(tmp_path, {'mask': mask, 'values': {204: 'medium', 50: 'slow'}})
    with pytest.raises(ScenarioError, match=r"speed.yaml: mask value 50 is named both 'a' and "
                                            r"'b'"):
        _scenario(tmp_path, {'mask': mask, 'values': {50: 'a', 20: 'c'},
                             'ranges': [{'name': 'b', 'mask': [45, 55]}]})
    with pytest.raises(ScenarioError, match='filter_values needs the filter'):
        _scenario(tmp_path, {'mask': mask, 'filter_values': {50: 'slow'}})
    with pytest.raises(ScenarioError, match=r"speed.yaml: zone 'walls' \(mask value 100\) "
                                            'covers no free cell'):
        _scenario(tmp_path, {'mask': mask, 'values': {50: 'slow', 20: 'medium', 100: 'walls'}})
    with pytest.raises(ScenarioError, match='filter type 9 is not one of'):
        _scenario(tmp_path, {'mask': mask, 'filter': {'type': 9}, 'values': {50: 'x'}})


def test_a_keepout_mask_as_obstacles_or_as_zones(tmp_path):
    px = np.full((41, 61), 255, np.uint8)
    px[15:25, 25:32] = 0                               # lethal keepout (100) in the open
    px[2:6, 30:50] = 153                               # a grey lane: mask 40
    keep = str(write_map(tmp_path, 'keep', px, mode='scale', occupied_thresh=1.0,
                         free_thresh=0.0))
    speed = {'mask': str(_speed_mask(tmp_path)), 'values': {50: 'slow', 20: 'medium'}}
    scen = _scenario(tmp_path, [speed,
                                {'mask': keep, 'filter': {'type': 'keepout'}, 'obstacles': 100,
                                 'ranges': [{'name': 'lane', 'mask': [1, 99]}]}])
    assert scen.zone_names == ('slow', 'medium', 'lane')
    assert np.all(scen.grid.values[16:26, 25:32] == 100)        # image rows flip: 40 - row
    assert scen.map_lattice.unsafe[20, 28] and scen.extra_obstacles.sum() == 10 * 7
    as_zone = _scenario(tmp_path, {'mask': keep, 'values': {100: 'keepout', 40: 'lane'}})
    assert as_zone.zone_names == ('keepout', 'lane') and not as_zone.grid.values[20, 28]


def test_polygons_one_name_many_areas_and_labels(tmp_path):
    a = [[0.2, 0.2], [0.8, 0.2], [0.8, 0.6], [0.2, 0.6]]
    b = [[2.2, 1.4], [2.8, 1.4], [2.8, 1.8], [2.2, 1.8]]
    scen = _scenario(tmp_path, {'polygons': [{'name': 'bay', 'label': 'Loading bay',
                                              'points': a},
                                             {'name': 'bay', 'points': b}]})
    assert scen.zone_names == ('bay',) and scen.labels == ('Loading bay',)
    assert (scen.zone_of == 0).sum() == 12 * 8 * 2
    with pytest.raises(ScenarioError, match="zone 'bay' has two labels"):
        _scenario(tmp_path, {'polygons': [{'name': 'bay', 'label': 'x', 'points': a},
                                          {'name': 'bay', 'label': 'y', 'points': b}]})


def _cropped(grid: GridMap) -> GridMap:
    return GridMap(grid.values[:, :50].copy(), grid.resolution, grid.origin)


def test_a_cropped_live_map_redraws_polygons_and_asks_a_mask_only_for_masks(tmp_path):
    poly = _scenario(tmp_path, {'polygons': [{'name': 'bay', 'points': [
        [0.2, 0.2], [0.8, 0.2], [0.8, 0.6], [0.2, 0.6]]}]})
    live = poly.with_grid(_cropped(poly.grid))                 # a mask could not help here
    assert live.zone_of.shape == (41, 50) and (live.zone_of == 0).sum() == 12 * 8
    mask = _scenario(tmp_path, {'mask': str(_speed_mask(tmp_path)),
                                'values': {50: 'slow', 20: 'medium'}})
    with pytest.raises(ValueError, match='serve a zone mask for it on zone_mask'):
        mask.with_grid(_cropped(mask.grid))
    with pytest.raises(ValueError, match='polygons only'):
        poly.with_grid(poly.grid, live_mask=poly.grid)
    px = np.full((41, 50), 255, np.uint8)
    px[2:6, 2:12] = 127
    px[30:38, 2:12] = 204
    px[(warehouse_pixels() == 0)[:, :50]] = 0
    cropped_mask = load_map_yaml(write_map(tmp_path, 'crop', px, mode='scale',
                                           occupied_thresh=1.0, free_thresh=0.0))
    live = mask.with_grid(_cropped(mask.grid), live_mask=cropped_mask)
    assert live.zone_names == ('slow', 'medium') and live.zone_of.shape == (41, 50)


def test_the_bundled_depot_reads_a_users_speed_and_keepout_masks():
    scen = load_scenario(ROOT / 'config' / 'scenarios' / 'depot.yaml')
    assert scen.zone_names == ('slow', 'aisles', 'crossing', 'office_lane')
    assert scen.labels[0] == 'Slow (50 %)' and scen.mask_costs.planner == 'navfn'
    free = ~scen.grid.blocked
    for k in range(4):
        assert ((scen.zone_of == k) & free).sum() > 1000
    assert scen.extra_obstacles.sum() > 500           # the keepout around the charger


def test_the_nav2_filter_snippet_follows_a_namespace_and_use_sim_time():
    import yaml
    doc = yaml.safe_load((ROOT / 'config' / 'nav2_preference_filter.yaml').read_text())
    server = doc['/**/costmap_filter_info_server']['ros__parameters']
    manager = doc['/**/lifecycle_manager_filters']['ros__parameters']
    keepout = doc['global_costmap']['global_costmap']['ros__parameters']['preference_filter']
    assert 'use_sim_time' not in server and 'use_sim_time' not in manager   # left to launch
    for topic in (server['mask_topic'], server['filter_info_topic'],
                  keepout['filter_info_topic']):
        assert not topic.startswith('/')                 # relative: follows the namespace
    assert server['filter_info_topic'] == keepout['filter_info_topic']
    assert server['mask_topic'] == 'preference_mask'     # what the learner publishes
    assert (server['type'], server['base'], server['multiplier']) == (0, 0.0, 1.0)


@pytest.mark.parametrize('zones, reason', [
    ([], 'must not be empty'),
    ([5], 'exactly one of mask'),
    ({'mask': 'SPEED', 'values': {'abc': 'n'}}, "'abc' is not a number"),
    ({'mask': 'SPEED', 'values': {50: ['a']}}, 'is empty or reserved'),
    ({'mask': 'SPEED', 'values': {50: 'time'}}, 'is empty or reserved'),
    ({'mask': 'SPEED', 'values': {50: {'name': 'a', 'colour': 1}}}, 'a zone is a name or'),
    ({'mask': 'SPEED', 'values': [50]}, 'must map values to zone names'),
    ({'mask': 'SPEED', 'ranges': [{'name': 'x', 'mask': 'a'}]}, r'expected \[lo, hi\]'),
    ({'mask': 'SPEED', 'ranges': [{'name': 'x', 'mask': [0, 300]}]}, 'must lie in 1..100'),
    ({'mask': 'SPEED', 'ranges': [{'name': 'x'}]}, 'a range is'),
    ({'mask': 'SPEED', 'filter': {'type': 'speed_percent', 'base': 'x'},
      'values': {50: 'a'}}, "'x' is not a number"),
    ({'mask': 'SPEED', 'filter': {'type': 1, 'multiplier': 0.0}, 'filter_values': {5: 'a'}},
     'multiplier 0'),
    ({'mask': 'SPEED', 'obstacles': 'lethal'}, r'expected \[lo, hi\]'),
    ({'mask': 'SPEED'}, 'needs values, filter_values, ranges or obstacles'),
    ({'mask': 'SPEED', 'colour': 1, 'values': {50: 'a'}}, 'unknown keys'),
    ({'polygons': [{'name': 'a', 'points': [[0, 0], [1, 0], [1, 1]], 'z': 1}]},
     'expected {name'),
    ({'polygons': []}, 'non-empty list'),
])
def test_bad_zone_configs_are_one_clear_error(tmp_path, zones, reason):
    speed = str(_speed_mask(tmp_path))

    def fill(x):
        if isinstance(x, dict):
            return {k: fill(v) for k, v in x.items()}
        return speed if x == 'SPEED' else x
    with pytest.raises(ScenarioError, match=reason):
        _scenario(tmp_path, fill(zones))


def test_a_bad_preference_mask_block_is_one_clear_error(tmp_path):
    with pytest.raises(ScenarioError, match='preference_mask takes'):
        _scenario(tmp_path, {'polygons': [{'name': 'a', 'points': [[0.2, 0.2], [0.8, 0.2],
                                                                   [0.8, 0.6]]}]},
                  preference_mask=5)
