"""
Zones read from a Nav2 costmap-filter mask, as its user serves it, and the filter it feeds.

A mask is a map-format image (any ``mode``) read into *mask values*: the 0..100 (or -1) values
map_server publishes for it. The ``costmap_filter_info_server`` turns a mask value ``v`` into a
*filter value* ``base + multiplier * v`` (a speed limit in % or m/s, a keepout cost...). Zones are
named by mask value (``values``), by filter value (``filter_values``) or by inclusive ranges of
either (``ranges``); one name may take many values and ranges, and so many disconnected areas.
``obstacles`` makes mask values extra obstacles instead (a keepout mask's lethal areas).

Mask value 0 is never a zone (no speed limit, free keepout). Cells that are not free on the map
(walls, unknown) are ignored: their mask values need no name and cover nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Optional

import numpy as np
from pref_learning_ros.errors import ScenarioError

FILTER_TYPES = {'keepout': 0, 'speed_percent': 1, 'speed_absolute': 2, 'binary': 3,
                'zone_parameter': 4}
_TYPE_NAMES = {v: k for k, v in FILTER_TYPES.items()}
_SOURCE_KEYS = ('mask', 'filter', 'values', 'filter_values', 'ranges', 'obstacles')


@dataclass(frozen=True)
class FilterInfo:
    """A ``costmap_filter_info_server``'s ``type``, ``base`` and ``multiplier``."""

    kind: int = 0
    base: float = 0.0
    multiplier: float = 1.0

    def value(self, mask_value: np.ndarray) -> np.ndarray:
        """Return the filter value of mask values: ``base + multiplier * v``."""
        return self.base + self.multiplier * np.asarray(mask_value, dtype=float)

    def describe(self) -> str:
        return (f'{_TYPE_NAMES.get(self.kind, self.kind)} filter, value = {self.base:g} + '
                f'{self.multiplier:g} x mask')


@dataclass(frozen=True)
class Rule:
    """One selector: mask values ``lo..hi`` (inclusive) -> zone ``name`` (None: obstacle)."""

    lo: float
    hi: float
    name: Optional[str]
    label: Optional[str]
    text: str                     # how the user wrote it, for error messages


@dataclass(frozen=True)
class MaskZones:
    """The zone rules of one mask source; ``apply`` reads them on a mask's values."""

    rules: tuple[Rule, ...]
    info: Optional[FilterInfo]
    where: str                    # the mask file (or topic) named in every refusal

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r.name for r in self.rules if r.name is not None))

    def labels(self) -> dict[str, str]:
        """Return ``{name: label}`` for the zones that were given one."""
        return {r.name: r.label for r in self.rules if r.name and r.label}

    def apply(self, mask_values: np.ndarray, free: np.ndarray, where: Optional[str] = None
              ) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """
        Return ``({zone name: cells}, obstacle cells)`` for mask values ``[y, x]``.

        ``ScenarioError`` (naming the file and the value) when a free cell holds a positive
        mask value that no rule names, or when two zones claim the same free cell.
        """
        w = where or self.where
        v = np.asarray(mask_values)
        cells: dict[str, np.ndarray] = {}
        taken = np.zeros(v.shape, dtype=bool)
        obstacles = np.zeros(v.shape, dtype=bool)
        for r in self.rules:
            hit = (v >= r.lo - 1e-9) & (v <= r.hi + 1e-9) & (v > 0)
            if r.name is None:
                obstacles |= hit
            else:
                cells[r.name] = cells.get(r.name, np.zeros(v.shape, dtype=bool)) | hit
        for name, hit in cells.items():
            clash = hit & taken & free
            if np.any(clash):
                val = int(v[clash][0])
                other = next(n for n, c in cells.items() if n != name and np.any(c & clash))
                raise ScenarioError(f'{w}: mask value {val} is named both {other!r} and '
                                    f'{name!r} ({_rules_of(self.rules, val)})')
            taken |= hit
        named = taken | obstacles
        left = free & (v > 0) & ~named
        if np.any(left):
            extra = sorted(int(x) for x in np.unique(v[left]))
            raise ScenarioError(f'{w}: free cells of the map hold mask values {extra[:12]} that '
                                f'no zone names{self._hint(extra[0])} (name them in values, '
                                'filter_values or ranges; cells that are not free on the map '
                                'need no name)')
        return cells, obstacles & free

    def _hint(self, v: int) -> str:
        if self.info is None:
            return ''
        return f' (mask value {v} is filter value {float(self.info.value(v)):g})'


def _rules_of(rules: tuple[Rule, ...], v: int) -> str:
    return ', '.join(r.text for r in rules if r.lo - 1e-9 <= v <= r.hi + 1e-9)


def _zone_ref(raw: Any, where: str) -> tuple[str, Optional[str]]:
    """Read a zone given as ``name`` or ``{name, label}``."""
    if isinstance(raw, Mapping):
        unknown = sorted(set(raw) - {'name', 'label'})
        if 'name' not in raw or unknown:
            raise ScenarioError(f'{where}: a zone is a name or {{name: ..., label: ...}}, got '
                                f'{dict(raw)!r}')
        label = raw.get('label')
        return check_name(raw['name'], where), (None if label is None else str(label))
    return check_name(raw, where), None


def check_name(raw: Any, where: str) -> str:
    """Return a zone name, refusing empty names and the reserved feature name ``time``."""
    name = str(raw).strip() if isinstance(raw, (str, int, float)) else ''
    if not name or name == 'time':
        raise ScenarioError(f'{where}: zone name {raw!r} is empty or reserved')
    return name


def _number(raw: Any, where: str) -> float:
    try:
        v = float(raw)
    except (TypeError, ValueError):
        raise ScenarioError(f'{where}: {raw!r} is not a number') from None
    if not np.isfinite(v):
        raise ScenarioError(f'{where}: {raw!r} is not finite')
    return v


def filter_info(raw: Any, where: str) -> Optional[FilterInfo]:
    """Parse ``filter: {type, base, multiplier}`` (type as a number or a name)."""
    if raw is None:
        return None
    if not isinstance(raw, Mapping) or sorted(set(raw) - {'type', 'base', 'multiplier'}):
        raise ScenarioError(f'{where}: filter must be {{type: ..., base: ..., multiplier: ...}} '
                            f'as the costmap_filter_info_server has them, got {raw!r}')
    kind = raw.get('type', 0)
    kind = FILTER_TYPES.get(kind, kind) if isinstance(kind, str) else kind
    if kind not in _TYPE_NAMES:
        raise ScenarioError(f'{where}: filter type {raw.get("type")!r} is not one of '
                            f'{sorted(_TYPE_NAMES)} or {sorted(FILTER_TYPES)}')
    info = FilterInfo(int(kind), _number(raw.get('base', 0.0), f'{where}: filter.base'),
                      _number(raw.get('multiplier', 1.0), f'{where}: filter.multiplier'))
    return info


def _mask_value(raw: Any, where: str, reading: Any) -> float:
    v = _number(raw, where)
    if not 1 <= v <= 100 or v != int(v):
        hint = ''
        if reading is not None and 0 <= v <= 255 and v == int(v):
            hint = (f'; mask values are what map_server publishes for the mask: in its '
                    f'{reading.mode} mode a pixel of {int(v)} reads as {reading.value_of(int(v))}')
        raise ScenarioError(f'{where}: zone mask value {raw!r} must be an integer in 1..100 (0 is '
                            f'no zone){hint}')
    return v


def _filter_to_mask(lo: float, hi: float, info: FilterInfo, where: str) -> tuple[float, float]:
    if info.multiplier == 0:
        raise ScenarioError(f'{where}: filter.multiplier 0 gives every mask value the same '
                            'filter value: name zones by mask value')
    a, b = (lo - info.base) / info.multiplier, (hi - info.base) / info.multiplier
    return min(a, b), max(a, b)


def mask_source(cfg: Mapping[str, Any], where: str, reading: Any = None) -> MaskZones:
    """Parse one mask source (``mask`` plus its selectors) of a scenario's ``zones``."""
    unknown = sorted(set(cfg) - set(_SOURCE_KEYS))
    if unknown:
        raise ScenarioError(f'{where}: zones: unknown keys {unknown} (known: {_SOURCE_KEYS})')
    info = filter_info(cfg.get('filter'), where)
    rules: list[Rule] = []
    for key, raw in _mapping(cfg.get('values'), 'values', where).items():
        w = f'{where}: zones.values[{key!r}]'
        v = _mask_value(key, w, reading)
        rules.append(Rule(v, v, *_zone_ref(raw, w), f'mask value {int(v)}'))
    fv = _mapping(cfg.get('filter_values'), 'filter_values', where)
    if fv and info is None:
        raise ScenarioError(f'{where}: zones.filter_values needs the filter: {{type, base, '
                            'multiplier}} of the costmap_filter_info_server')
    for key, raw in fv.items():
        w = f'{where}: zones.filter_values[{key!r}]'
        f = _number(key, w)
        half = 0.5 * abs(info.multiplier) * (1 - 1e-9)
        lo, hi = _filter_to_mask(f - half, f + half, info, w)
        rules.append(Rule(lo, hi, *_zone_ref(raw, w), f'filter value {f:g}'))
    for k, rng in enumerate(_list(cfg.get('ranges'), 'ranges', where)):
        rules.append(_range(rng, info, f'{where}: zones.ranges[{k}]'))
    if cfg.get('obstacles') is not None:
        lo, hi = _span(cfg['obstacles'], f'{where}: zones.obstacles')
        rules.append(Rule(lo, hi, None, None, f'obstacles {lo:g}..{hi:g}'))
    if not any(r.name for r in rules) and not any(r.name is None for r in rules):
        raise ScenarioError(f'{where}: a zone mask needs values, filter_values, ranges or '
                            'obstacles')
    return MaskZones(tuple(rules), info, where)


def _range(rng: Any, info: Optional[FilterInfo], w: str) -> Rule:
    if not isinstance(rng, Mapping) or 'name' not in rng or (('mask' in rng) == ('filter' in rng)):
        raise ScenarioError(f'{w}: a range is {{name: ..., mask: [lo, hi]}} or {{name: ..., '
                            f'filter: [lo, hi]}}, got {rng!r}')
    ref = {k: rng[k] for k in ('name', 'label') if k in rng}
    name, label = _zone_ref(ref, w)
    if 'mask' in rng:
        lo, hi = _span(rng['mask'], f'{w}.mask')
        return Rule(lo, hi, name, label, f'mask values {lo:g}..{hi:g}')
    if info is None:
        raise ScenarioError(f'{w}: a filter range needs the filter: {{type, base, multiplier}}')
    flo, fhi = _span(rng['filter'], f'{w}.filter', mask=False)
    lo, hi = _filter_to_mask(flo, fhi, info, w)
    return Rule(lo, hi, name, label, f'filter values {flo:g}..{fhi:g}')


def _span(raw: Any, where: str, mask: bool = True) -> tuple[float, float]:
    if isinstance(raw, (int, float)) and not isinstance(raw, bool):
        raw = [raw, raw]
    if not isinstance(raw, (list, tuple)) or len(raw) != 2:
        raise ScenarioError(f'{where}: expected [lo, hi] or one value, got {raw!r}')
    lo, hi = sorted(_number(x, where) for x in raw)
    if mask and (lo < 1 or hi > 100):
        raise ScenarioError(f'{where}: mask values {raw!r} must lie in 1..100 (0 is no zone)')
    return lo, hi


def _mapping(raw: Any, key: str, where: str) -> Mapping:
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise ScenarioError(f'{where}: zones.{key} must map values to zone names')
    return raw


def _list(raw: Any, key: str, where: str) -> list:
    if raw is None:
        return []
    if not isinstance(raw, list):
        raise ScenarioError(f'{where}: zones.{key} must be a list')
    return raw
