"""Map files written by the tests themselves (PGM/PNG + map_server YAML) and small maps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pref_learning_ros.environments.map.mapfile import write_pgm


def write_map(folder: Path, stem: str, pixels: np.ndarray, *, resolution: float = 0.05,
              origin=(0.0, 0.0, 0.0), mode: str = 'trinary', negate: int = 0,
              occupied_thresh: float = 0.65, free_thresh: float = 0.25,
              png: bool = False) -> Path:
    """Write ``pixels`` (rows top first; (h, w) grey or (h, w, 4) RGBA) and its YAML."""
    folder.mkdir(parents=True, exist_ok=True)
    if png:
        from PIL import Image
        image = f'{stem}.png'
        Image.fromarray(np.asarray(pixels, dtype=np.uint8)).save(folder / image)
    else:
        image = f'{stem}.pgm'
        write_pgm(folder / image, pixels)
    yaml_path = folder / f'{stem}.yaml'
    yaml_path.write_text(f'image: {image}\nresolution: {resolution!r}\n'
                         f'origin: [{origin[0]!r}, {origin[1]!r}, {origin[2]!r}]\n'
                         f'negate: {negate}\noccupied_thresh: {occupied_thresh!r}\n'
                         f'free_thresh: {free_thresh!r}\nmode: {mode}\n')
    return yaml_path


def warehouse_pixels(w: int = 61, h: int = 41) -> np.ndarray:
    """Return a small odd-sized map: border walls, two blocks and a pillar (254 free, 0 wall)."""
    img = np.full((h, w), 254, dtype=np.uint8)
    img[0, :] = img[-1, :] = 0
    img[:, 0] = img[:, -1] = 0
    img[8:22, 15:22] = 0
    img[25:36, 35:44] = 0
    img[10:14, 45:48] = 0
    return img


NAV2_W, NAV2_H, NAV2_RES = 1700, 1000, 0.03       # the size of Nav2's example warehouse
NAV2_ZONES = ('main_aisle', 'dock', 'cross_aisle', 'walkway', 'charging', 'fragile')


def nav2_warehouse() -> tuple[np.ndarray, np.ndarray]:
    """
    Return a 51 x 30 m warehouse at 0.03 m: ``values[y, x]`` (row 0 at the bottom), zones.

    Real-size layout, deterministic: 0.3 m outer walls; a dock (x < 8 m) with pallets; a 4 m
    main aisle along the bottom; seven back-to-back rack rows (2.2 m deep, 3 m aisles between
    them) cut by a 2.5 m cross aisle; a walkway along the top; charging bays on the right; an
    office with a door; pillars; an unmapped corner. Zone ``k`` of ``NAV2_ZONES`` is value ``k``
    of the zone array (-1 outside zones).
    """
    def c(m: float) -> int:
        return int(round(m / NAV2_RES))

    v = np.zeros((NAV2_H, NAV2_W), np.int8)
    wall = c(0.3)
    v[:wall], v[-wall:], v[:, :wall], v[:, -wall:] = 100, 100, 100, 100
    for k in range(7):                                  # rack rows: x0 .. x0 + 2.2 m
        x0 = c(10.0 + 5.2 * k)
        v[c(5.0):c(14.5), x0:x0 + c(2.2)] = 100
        v[c(17.0):c(26.0), x0:x0 + c(2.2)] = 100
    for y0 in (6.0, 9.0, 12.0):                         # pallets on the dock
        v[c(y0):c(y0 + 1.2), c(3.0):c(4.2)] = 100
    v[c(20.0):c(20.3), :c(8.0)] = 100                   # the office: a wall with a door
    v[c(20.0):c(20.3), c(3.0):c(4.2)] = 0
    v[c(20.0):, c(8.0):c(8.3)] = 100
    for x in (12.0, 22.0, 32.0, 42.0):                  # pillars in the main aisle
        v[c(2.0):c(2.4), c(x):c(x + 0.4)] = 100
    v[c(27.0):, c(46.0):] = -1                          # unmapped corner
    v[:wall], v[-wall:], v[:, :wall], v[:, -wall:] = 100, 100, 100, 100
    zone = np.full((NAV2_H, NAV2_W), -1, np.int32)
    zone[wall:c(4.5), c(8.3):-wall] = 0                 # main aisle
    zone[wall:c(20.0), wall:c(8.0)] = 1                 # dock
    zone[c(14.5):c(17.0), c(10.0):c(46.0)] = 2          # cross aisle
    zone[c(26.5):-wall, c(8.3):c(46.0)] = 3             # walkway
    zone[c(5.0):c(15.0), c(47.0):-wall] = 4             # charging
    zone[c(17.0):c(26.0), c(36.0):c(46.0)] = 5          # fragile goods aisles
    zone[v != 0] = -1
    return v, zone


def nav2_warehouse_scenario(folder: Path, pairs=None, bank_size: int = 200) -> Path:
    """Write the warehouse map (PGM + YAML, zones as a raw mask) and a scenario; its path."""
    values, zone = nav2_warehouse()
    pix = np.full(values.shape, 254, np.uint8)
    pix[values == 100], pix[values == -1] = 0, 205
    write_map(folder, 'warehouse', pix[::-1], resolution=NAV2_RES, origin=(-5.0, -3.0, 0.0),
              free_thresh=0.196)
    write_map(folder, 'warehouse_zones', np.where(zone >= 0, 10 * (zone + 1), 0)[::-1]
              .astype(np.uint8), resolution=NAV2_RES, origin=(-5.0, -3.0, 0.0), mode='raw')
    pairs = pairs or [((-3.5, -1.5, 0.0), (35.0, 21.0)), ((-2.0, 13.0, 0.0), (43.5, 1.0))]
    lines = [f'  - {{start: [{s[0]}, {s[1]}, {s[2]}], goal: [{g[0]}, {g[1]}]}}' for s, g in pairs]
    values_txt = ', '.join(f'{10 * (k + 1)}: {n}' for k, n in enumerate(NAV2_ZONES))
    text = ('name: nav2-size-warehouse\nenvironment: map\nmap: warehouse.yaml\n'
            f'zones:\n  mask: warehouse_zones.yaml\n  values: {{{values_txt}}}\n'
            'planning: {planning_resolution: 0.25, robot_radius: 0.3, headings: 8, '
            'speed: 0.5, rotation_time: 4.0, path_spacing: 0.05}\n'
            'start_goal_pairs:\n' + '\n'.join(lines) + '\n'
            f'weights: {{distribution: cone, eta: 0.1}}\nlearning: {{bank_size: {bank_size}, '
            'p: 0.85}\n')
    path = folder / 'warehouse_scenario.yaml'
    path.write_text(text)
    return path
