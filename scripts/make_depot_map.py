#!/usr/bin/env python3
"""
Write the bundled Nav2-style depot: a map and the speed and keepout masks its user would have.

``config/maps/depot.{png,yaml}``: a 16 x 10 m depot at 0.05 m (320 x 200 cells), trinary, with
walls, racks, an office and an unknown border. The masks are drawn the way Nav2's costmap-filter
tutorials draw them: map-format images in ``scale`` mode (``occupied_thresh: 1.0``,
``free_thresh: 0.0``, so a grey pixel ``x`` reads as the mask value ``round(100 (255 - x) /
255)``), the map's walls copied in black, white where the filter does nothing:

- ``depot_speed_mask``: a speed filter in % (``type: 1, base: 100, multiplier: -1``, so the
  speed limit is 100 - mask): grey 127 (mask 50, limit 50 %) at the dock and at the office door
  (two areas, one zone), 204 (mask 20, limit 80 %) along the rack aisles, 191 (mask 25, limit
  75 %) on the crossing;
- ``depot_keepout_mask``: a keepout filter (``type: 0``): black (mask 100) around the charger,
  which the scenario makes an obstacle, and a grey lane (mask 40) past the office, a zone.

``config/scenarios/depot.yaml`` names them. Run it from anywhere; it overwrites the files.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

RES = 0.05
W, H = 320, 200
ORIGIN = (0.0, 0.0, 0.0)
FREE_PX, WALL_PX, UNKNOWN_PX, WHITE = 254, 0, 205, 255


def box(img: np.ndarray, x0: float, x1: float, y0: float, y1: float, value: int) -> None:
    """Fill the rectangle ``[x0, x1) x [y0, y1)`` (metres from the map corner, y up)."""
    c0, c1 = int(round(x0 / RES)), int(round(x1 / RES))
    r0, r1 = H - int(round(y1 / RES)), H - int(round(y0 / RES))   # image row 0 is the top
    img[max(r0, 0):max(r1, 0), max(c0, 0):max(c1, 0)] = value


def occupancy() -> np.ndarray:
    img = np.full((H, W), UNKNOWN_PX, dtype=np.uint8)
    box(img, 0.2, 15.8, 0.2, 9.8, WALL_PX)                   # outer wall
    box(img, 0.35, 15.65, 0.35, 9.65, FREE_PX)
    box(img, 0.35, 4.0, 6.5, 6.65, WALL_PX)                  # office wall, door at 2.4-3.4
    box(img, 2.4, 3.4, 6.5, 6.65, FREE_PX)
    box(img, 4.0, 4.15, 6.5, 9.65, WALL_PX)
    for x0 in (6.0, 8.6, 11.2):                              # three racks, 1 m deep
        box(img, x0, x0 + 1.0, 2.5, 7.5, WALL_PX)
    box(img, 14.2, 15.65, 8.4, 9.65, WALL_PX)                # charger cabinet
    return img


def walls_in(mask: np.ndarray, occ: np.ndarray) -> np.ndarray:
    """Copy the map's walls into a mask in black, as the tutorials' masks have them."""
    return np.where(occ == WALL_PX, WALL_PX, mask).astype(np.uint8)


def speed_mask(occ: np.ndarray) -> np.ndarray:
    img = np.full((H, W), WHITE, dtype=np.uint8)
    box(img, 0.35, 1.8, 0.35, 6.5, 127)                      # dock: 50 %
    box(img, 2.0, 3.8, 5.3, 6.5, 127)                        # in front of the office door: 50 %
    for x0 in (4.6, 7.0, 9.6, 12.2):                         # rack aisles: 80 %
        box(img, x0, x0 + 1.4, 2.5, 7.5, 204)
    box(img, 4.6, 13.6, 1.4, 2.5, 191)                       # crossing below the racks: 75 %
    return walls_in(img, occ)


def keepout_mask(occ: np.ndarray) -> np.ndarray:
    img = np.full((H, W), WHITE, dtype=np.uint8)
    box(img, 13.6, 15.65, 7.6, 9.65, WALL_PX)                # keep out around the charger
    box(img, 4.15, 13.6, 8.0, 9.65, 153)                     # the lane past the office: 40
    return walls_in(img, occ)


def write_yaml(path: Path, image: str, mode: str, occupied: float, free: float) -> None:
    path.write_text(f'image: {image}\nmode: {mode}\nresolution: {RES}\n'
                    f'origin: [{ORIGIN[0]}, {ORIGIN[1]}, {ORIGIN[2]}]\nnegate: 0\n'
                    f'occupied_thresh: {occupied}\nfree_thresh: {free}\n')


def main() -> None:
    from PIL import Image
    out = Path(__file__).resolve().parent.parent / 'config' / 'maps'
    out.mkdir(parents=True, exist_ok=True)
    occ = occupancy()
    for stem, img, mode, thresholds in (('depot', occ, 'trinary', (0.65, 0.196)),
                                        ('depot_speed_mask', speed_mask(occ), 'scale', (1.0, 0.0)),
                                        ('depot_keepout_mask', keepout_mask(occ), 'scale',
                                         (1.0, 0.0))):
        Image.fromarray(img).save(out / f'{stem}.png', optimize=True)
        write_yaml(out / f'{stem}.yaml', f'{stem}.png', mode, *thresholds)
    print(f'wrote {out}/depot.{{png,yaml}}, depot_speed_mask.* and depot_keepout_mask.* '
          f'({W}x{H} cells at {RES} m)')


if __name__ == '__main__':
    main()
