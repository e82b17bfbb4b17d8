"""Nav2 map files and zones: all three modes, negate, thresholds, flips, geometry, errors."""

import math

from map_helpers import warehouse_pixels, write_map
import numpy as np
from pref_learning_ros.environments.map.mapfile import GridMap, load_map_yaml, read_pgm
from pref_learning_ros.environments.map.zones import zones_from_mask, zones_from_polygons
from pref_learning_ros.errors import ScenarioError
import pytest

OCC_T = 100 / 255          # p = (255 - 155) / 255 sits exactly on it
FREE_T = 50 / 255          # p = (255 - 205) / 255 sits exactly on it


def test_trinary_thresholds_are_inclusive_and_image_rows_flip(tmp_path):
    px = np.array([[155, 156, 205, 204, 0, 255, 254]], dtype=np.uint8)
    img = np.vstack([px, np.full((2, 7), 254, np.uint8)])           # 3 rows, 7 columns
    g = load_map_yaml(write_map(tmp_path, 'm', img, occupied_thresh=OCC_T, free_thresh=FREE_T))
    assert g.values.shape == (3, 7)
    top = g.values[2]                                                # image row 0 = top
    assert top.tolist() == [100, -1, 0, -1, 100, 0, 0]
    assert np.all(g.values[:2] == 0)


def test_negate_reads_white_as_occupied(tmp_path):
    img = np.array([[0, 255, 100]], dtype=np.uint8)
    g = load_map_yaml(write_map(tmp_path, 'm', img, negate=1, occupied_thresh=OCC_T,
                                free_thresh=FREE_T))
    assert g.values[0].tolist() == [0, 100, 100]                    # p = x / 255


def test_scale_mode_interpolates_and_alpha_is_unknown(tmp_path):
    grey = np.array([[255, 0, 180, 130]], dtype=np.uint8)
    rgba = np.zeros((1, 4, 4), np.uint8)
    rgba[..., :3] = grey[..., None]
    rgba[..., 3] = [255, 255, 255, 128]
    g = load_map_yaml(write_map(tmp_path, 'm', rgba, mode='scale', png=True,
                                occupied_thresh=0.65, free_thresh=0.25))
    p = (255 - 180) / 255
    assert g.values[0].tolist() == [0, 100, round(100 * (p - 0.25) / 0.4), -1]


def test_raw_mode_keeps_values_and_above_100_is_unknown(tmp_path):
    img = np.array([[0, 37, 100, 101, 255]], dtype=np.uint8)
    g = load_map_yaml(write_map(tmp_path, 'm', img, mode='raw'))
    assert g.values[0].tolist() == [0, 37, 100, -1, -1]


def test_pgm_ascii_and_comments(tmp_path):
    (tmp_path / 'a.pgm').write_text('P2\n# made by hand\n3 2\n15\n0 15 7\n15 15 0\n')
    assert read_pgm(tmp_path / 'a.pgm').tolist() == [[0, 255, 119], [255, 255, 0]]


@pytest.mark.parametrize('origin', [(0.0, 0.0, 0.0), (-3.2, 1.7, 0.0), (2.5, -4.0, 0.7),
                                    (1.0, 1.0, -2.9)])
def test_cell_metre_conversions_round_trip(origin):
    g = GridMap(np.zeros((41, 61), np.int8), 0.05, origin)
    rng = np.random.default_rng(3)
    mx, my = rng.integers(0, 61, 500), rng.integers(0, 41, 500)
    x, y = g.cell_to_world(mx, my)
    bx, by = g.world_to_cell(x, y)
    assert np.array_equal(bx, mx) and np.array_equal(by, my)
    u, v = rng.uniform(-5, 5, 50), rng.uniform(-5, 5, 50)
    uu, vv = g.world_to_local(*g.local_to_world(u, v))
    assert np.allclose(uu, u) and np.allclose(vv, v)
    # the corner of cell (0, 0) is the origin, and +x of the grid points along the origin yaw
    cx, cy = g.local_to_world(0.0, 0.0)
    assert (float(cx), float(cy)) == pytest.approx(origin[:2])
    ex, ey = g.local_to_world(1.0, 0.0)
    assert math.atan2(ey - cy, ex - cx) == pytest.approx(origin[2])
    far = g.world_to_cell(*g.local_to_world(np.array([-0.01, 3.06, 1.0]),
                                            np.array([1.0, 1.0, 2.06])))
    assert far[0].tolist() == [-1, -1, -1]


def test_odd_sized_map_keeps_its_shape(tmp_path):
    g = load_map_yaml(write_map(tmp_path, 'm', warehouse_pixels(61, 41),
                                origin=(-1.5, 2.25, 0.3)))
    assert (g.width, g.height, g.resolution) == (61, 41, 0.05)
    assert g.origin == pytest.approx((-1.5, 2.25, 0.3))
    assert g.values[0, 0] == 100 and g.values[20, 30] == 0


@pytest.mark.parametrize('line, message', [
    ('resolution: -1', 'resolution'), ('mode: fancy', 'mode'), ('negate: 3', 'negate'),
    ('origin: [1]', 'origin'), ('free_thresh: 0.9', 'free_thresh'),
    ('image: missing.pgm', 'cannot read image'),
])
def test_bad_map_files_are_clear_errors(tmp_path, line, message):
    path = write_map(tmp_path, 'm', warehouse_pixels())
    key = line.split(':')[0]
    text = '\n'.join(ln for ln in path.read_text().splitlines() if not ln.startswith(key))
    path.write_text(text + '\n' + line + '\n')
    with pytest.raises(ScenarioError, match=message):
        load_map_yaml(path)


def _grid(tmp_path, origin=(0.0, 0.0, 0.0)):
    return load_map_yaml(write_map(tmp_path, 'm', warehouse_pixels(), origin=origin))


def test_zones_from_mask(tmp_path):
    g = _grid(tmp_path)
    mask_px = np.zeros((41, 61), np.uint8)
    mask_px[1:10, 1:20] = 10                      # top-left in the image
    mask_px[30:40, 1:30] = 20
    mask = load_map_yaml(write_map(tmp_path, 'mask', mask_px, mode='raw'))
    zone_of, names = zones_from_mask(g, mask, {10: 'north', 20: 'south'}, 'test')
    assert names == ('north', 'south')
    assert (zone_of == 0).sum() == 9 * 19 and zone_of[40 - 5, 5] == 0 and zone_of[5, 5] == 1
    with pytest.raises(ScenarioError, match=r'test: .*mask values \[20\] that no zone names'):
        zones_from_mask(g, mask, {10: 'north'}, 'test')
    both, names = zones_from_mask(g, mask, {10: 'north', 20: 'north'}, 'test')  # one name,
    assert names == ('north',) and (both == 0).sum() == 9 * 19 + 10 * 29      # two areas
    other = load_map_yaml(write_map(tmp_path, 'mask2', mask_px, mode='raw', resolution=0.1))
    with pytest.raises(ScenarioError, match='size, resolution and origin'):
        zones_from_mask(g, other, {10: 'north', 20: 'south'}, 'test')


def test_zones_from_mask_reject_a_zone_on_walls_only(tmp_path):
    g = _grid(tmp_path)
    mask_px = np.zeros((41, 61), np.uint8)
    mask_px[0, :] = 30                            # the top wall: no free cell
    mask = load_map_yaml(write_map(tmp_path, 'mask', mask_px, mode='raw'))
    with pytest.raises(ScenarioError, match='covers no free cell'):
        zones_from_mask(g, mask, {30: 'wall'}, 'test')


def test_zones_from_polygons_with_yaw(tmp_path):
    g = _grid(tmp_path, origin=(1.0, -2.0, 0.5))
    square = np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.0], [0.5, 1.0]])   # grid-aligned metres
    x, y = g.local_to_world(square[:, 0], square[:, 1])
    zone_of, names = zones_from_polygons(
        g, [{'name': 'bay', 'points': np.column_stack([x, y]).tolist()}], 'test')
    assert names == ('bay',)
    assert (zone_of == 0).sum() == 20 * 10           # 1.0 x 0.5 m of 0.05 m cells
    assert zone_of[15, 15] == 0 and zone_of[5, 5] == -1


def test_polygon_errors(tmp_path):
    g = _grid(tmp_path)
    a = {'name': 'a', 'points': [[0.2, 0.2], [1.0, 0.2], [1.0, 1.0]]}
    b = {'name': 'b', 'points': [[0.5, 0.3], [1.2, 0.3], [1.2, 1.2]]}
    with pytest.raises(ScenarioError, match="zone 'b' overlaps zone 'a'"):
        zones_from_polygons(g, [a, b], 'test')
    out = {'name': 'out', 'points': [[0.2, 0.2], [9.0, 0.2], [1.0, 1.0]]}
    with pytest.raises(ScenarioError, match='outside the map'):
        zones_from_polygons(g, [out], 'test')
    tiny = {'name': 'tiny', 'points': [[0.201, 0.201], [0.202, 0.201], [0.202, 0.202]]}
    with pytest.raises(ScenarioError, match='covers no free cell'):
        zones_from_polygons(g, [tiny], 'test')
    with pytest.raises(ScenarioError, match='three'):
        zones_from_polygons(g, [{'name': 'x', 'points': [[0, 0], [1, 1]]}], 'test')
