"""
Nav2 map files (map_server YAML + PGM/PNG image) read into occupancy values, and cell geometry.

The YAML keys are map_server's: ``image`` (relative to the YAML), ``resolution``, ``origin``
``[x, y, yaw]`` (pose of the lower-left corner of the lower-left pixel; yaw counter-clockwise),
``negate``, ``occupied_thresh``, ``free_thresh`` and ``mode`` (``trinary``, ``scale``, ``raw``).
Image row 0 is the *top* of the map; ``GridMap.values`` row 0 is the *bottom*, as in
``nav_msgs/OccupancyGrid``: the flip happens once, in ``pixels_to_values``.

Thresholds follow Nav2's loader (``map_io.cpp``): with ``p = (255 - x) / 255`` (``x / 255`` when
``negate``), a pixel is occupied when ``p >= occupied_thresh`` and free when ``p <= free_thresh``
(the old ROS 1 wiki says > and <; we use Nav2's reading).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path as FsPath
from typing import Any, Mapping, Optional

import numpy as np
from pref_learning_ros.errors import ScenarioError

FREE, OCCUPIED, UNKNOWN = 0, 100, -1
MODES = ('trinary', 'scale', 'raw')


@dataclass(frozen=True)
class GridMap:
    """
    Occupancy values ``values[y, x]`` (int8, -1..100, row 0 at the bottom) and their geometry.

    ``origin`` is ``(x, y, yaw)``: the map-frame pose of the lower-left corner of cell (0, 0).
    """

    values: np.ndarray
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def height(self) -> int:
        return int(self.values.shape[0])

    @property
    def width(self) -> int:
        return int(self.values.shape[1])

    @property
    def blocked(self) -> np.ndarray:
        """Cells a robot may not enter: occupied or unknown (anything but exactly free)."""
        return self.values != FREE

    def same_geometry(self, other: 'GridMap', tol: float = 1e-6) -> bool:
        """Return whether ``other`` covers exactly the same cells (size, resolution, origin)."""
        return (self.values.shape == other.values.shape
                and abs(self.resolution - other.resolution) <= tol * self.resolution
                and all(abs(a - b) <= 1e-6 for a, b in zip(self.origin, other.origin)))

    def cell_to_world(self, mx: np.ndarray, my: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Map-frame metres of the centres of cells ``(mx, my)`` (origin yaw applied)."""
        return self.local_to_world((np.asarray(mx, float) + 0.5) * self.resolution,
                                   (np.asarray(my, float) + 0.5) * self.resolution)

    def local_to_world(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grid-aligned metres ``(u, v)`` from cell (0, 0)'s corner -> map-frame ``(x, y)``."""
        c, s = math.cos(self.origin[2]), math.sin(self.origin[2])
        u, v = np.asarray(u, float), np.asarray(v, float)
        return self.origin[0] + c * u - s * v, self.origin[1] + s * u + c * v

    def world_to_local(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Map-frame ``(x, y)`` -> grid-aligned metres ``(u, v)`` (inverse of local_to_world)."""
        c, s = math.cos(self.origin[2]), math.sin(self.origin[2])
        dx, dy = np.asarray(x, float) - self.origin[0], np.asarray(y, float) - self.origin[1]
        return c * dx + s * dy, -s * dx + c * dy

    def world_to_cell(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cells holding map-frame points; -1 in both where a point lies outside the map."""
        u, v = self.world_to_local(x, y)
        mx = np.floor(u / self.resolution).astype(int)
        my = np.floor(v / self.resolution).astype(int)
        out = (mx < 0) | (my < 0) | (mx >= self.width) | (my >= self.height)
        return np.where(out, -1, mx), np.where(out, -1, my)


def read_pgm(path: FsPath) -> np.ndarray:
    """Read a binary (P5) or ASCII (P2) PGM into ``uint8`` rows (row 0 at the top)."""
    raw = path.read_bytes()
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:          # magic, width, height, maxval; '#' starts a comment
        while pos < len(raw) and raw[pos:pos + 1].isspace():
            pos += 1
        if raw[pos:pos + 1] == b'#':
            pos = raw.find(b'\n', pos) + 1 or len(raw)
            continue
        end = pos
        while end < len(raw) and not raw[end:end + 1].isspace():
            end += 1
        if end == pos:
            raise ValueError('truncated PGM header')
        tokens.append(raw[pos:end])
        pos = end
    magic, w, h, maxval = tokens[0], int(tokens[1]), int(tokens[2]), int(tokens[3])
    if magic not in (b'P5', b'P2') or w < 1 or h < 1 or not 0 < maxval < 65536:
        raise ValueError(f'not a supported PGM (magic {magic!r}, {w}x{h}, maxval {maxval})')
    if magic == b'P2':
        data = np.array(raw[pos:].split(), dtype=np.int64)
    else:
        dtype = np.dtype('>u2') if maxval > 255 else np.uint8
        data = np.frombuffer(raw, dtype=dtype, count=w * h, offset=pos + 1).astype(np.int64)
    if data.size != w * h:
        raise ValueError(f'PGM holds {data.size} pixels, header says {w}x{h}')
    return np.round(data.reshape(h, w) * (255.0 / maxval)).astype(np.uint8)


def write_pgm(path: FsPath, pixels: np.ndarray) -> None:
    """Write ``uint8`` rows (row 0 at the top) as a binary PGM."""
    a = np.asarray(pixels, dtype=np.uint8)
    path.write_bytes(f'P5\n{a.shape[1]} {a.shape[0]}\n255\n'.encode() + a.tobytes())


def read_image(path: FsPath) -> tuple[np.ndarray, Optional[np.ndarray]]:
    """Return ``(grey uint8 rows, alpha in 0..1 or None)``; colour images average channels."""
    if path.suffix.lower() == '.pgm':
        return read_pgm(path), None
    from PIL import Image  # Pillow comes with matplotlib
    with Image.open(path) as img:
        a = np.asarray(img.convert('RGBA') if img.mode in ('RGBA', 'LA', 'P') else img)
    if a.ndim == 2:
        return _to_uint8(a), None
    alpha = a[..., 3] / 255.0 if a.shape[2] == 4 else None
    return np.round(a[..., :3].astype(float).mean(axis=2)).astype(np.uint8), alpha


def _to_uint8(a: np.ndarray) -> np.ndarray:
    if a.dtype == bool:
        return np.where(a, 255, 0).astype(np.uint8)
    if a.dtype == np.uint16:
        return np.round(a / 257.0).astype(np.uint8)
    return a.astype(np.uint8)


def pixels_to_values(pixels: np.ndarray, alpha: Optional[np.ndarray], mode: str, negate: bool,
                     occupied_thresh: float, free_thresh: float) -> np.ndarray:
    """Nav2's pixel -> occupancy reading; returns ``values[y, x]`` with row 0 at the bottom."""
    x = np.asarray(pixels, dtype=float)
    if mode == 'raw':
        out = np.where(x >= 101, UNKNOWN, x)
    else:
        p = x / 255.0 if negate else (255.0 - x) / 255.0
        occ, free = p >= occupied_thresh, p <= free_thresh
        if mode == 'trinary':
            out = np.where(occ, OCCUPIED, np.where(free, FREE, UNKNOWN))
        else:
            mid = np.rint(100.0 * (p - free_thresh) / (occupied_thresh - free_thresh))
            out = np.where(occ, OCCUPIED, np.where(free, FREE, mid))
            if alpha is not None:
                out = np.where(alpha < 1.0, UNKNOWN, out)
    return out.astype(np.int8)[::-1].copy()


def _number(doc: Mapping[str, Any], key: str, default: Any, where: str) -> float:
    value = doc.get(key, default)
    if value is None:
        raise ScenarioError(f'{where}: missing key {key!r}')
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ScenarioError(f'{where}: {key} must be a number, got {value!r}') from None
    if not math.isfinite(v):
        raise ScenarioError(f'{where}: {key} must be finite, got {value!r}')
    return v


@dataclass(frozen=True)
class MapReading:
    """How a map YAML reads its pixels (mode, negate, thresholds) and where its image is."""

    mode: str
    negate: bool
    occupied_thresh: float
    free_thresh: float
    resolution: float
    origin: tuple[float, float, float]
    image: FsPath

    def value_of(self, pixel: int) -> int:
        """Return the cell value map_server publishes for one grey pixel value."""
        px = np.array([[pixel]], dtype=np.uint8)
        return int(pixels_to_values(px, None, self.mode, self.negate, self.occupied_thresh,
                                    self.free_thresh)[0, 0])


def read_map_settings(path: str | FsPath) -> MapReading:
    """Read and check a map_server YAML (not its image); every problem is a ``ScenarioError``."""
    path = FsPath(path)
    where = str(path)
    try:
        import yaml
        doc = yaml.safe_load(path.read_text())
    except Exception as exc:  # noqa: BLE001 - unreadable or malformed: one clear error
        raise ScenarioError(f'{where}: cannot read map file: {exc}') from None
    if not isinstance(doc, Mapping) or not isinstance(doc.get('image'), str):
        raise ScenarioError(f'{where}: a map file needs an image: key')
    res = _number(doc, 'resolution', None, where)
    if res <= 0:
        raise ScenarioError(f'{where}: resolution must be > 0, got {res}')
    origin = doc.get('origin', [0.0, 0.0, 0.0])
    if not isinstance(origin, (list, tuple)) or len(origin) not in (2, 3):
        raise ScenarioError(f'{where}: origin must be [x, y, yaw], got {origin!r}')
    org = [_number({'origin': o}, 'origin', 0.0, where) for o in origin] + [0.0]
    mode = str(doc.get('mode', 'trinary')).strip().lower()
    if mode not in MODES:
        raise ScenarioError(f'{where}: mode must be one of {MODES}, got {mode!r}')
    occ_t = _number(doc, 'occupied_thresh', 0.65, where)
    free_t = _number(doc, 'free_thresh', 0.25, where)
    if not 0.0 <= free_t < occ_t <= 1.0:
        raise ScenarioError(f'{where}: need 0 <= free_thresh < occupied_thresh <= 1, got '
                            f'{free_t} and {occ_t}')
    negate = doc.get('negate', 0)
    if negate not in (0, 1, True, False):
        raise ScenarioError(f'{where}: negate must be 0 or 1, got {negate!r}')
    image = FsPath(doc['image'])
    image = image if image.is_absolute() else path.parent / image
    return MapReading(mode, bool(negate), occ_t, free_t, res, (org[0], org[1], org[2]), image)


def load_map_yaml(path: str | FsPath) -> GridMap:
    """Read a map_server YAML and its image; every problem is a ``ScenarioError``."""
    r = read_map_settings(path)
    try:
        pixels, alpha = read_image(r.image)
    except Exception as exc:  # noqa: BLE001 - any decoding failure is a bad image
        raise ScenarioError(f'{path}: cannot read image {str(r.image)!r}: {exc}') from None
    values = pixels_to_values(pixels, alpha, r.mode, r.negate, r.occupied_thresh,
                              r.free_thresh)
    return GridMap(values, r.resolution, r.origin)
