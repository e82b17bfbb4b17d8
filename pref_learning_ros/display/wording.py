"""
The differences between two paths in plain words, shared by the terminal and the browser.

ROS-free and pure: feature vectors and names in, short English out, e.g. ``A drives 120 m more
through top aisle (left); takes 20 s less``, zones named by their scenario labels. A feature's
*kind* says how to word it: ``metres`` (a distance driven inside a named zone), ``seconds``
(the time of the path) or ``score`` (a unitless feature, worded with its phrase from
``PHRASES``). Every difference is said: none is left out as "smaller".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Optional, Sequence

import numpy as np

KINDS = ('metres', 'seconds', 'score')

# How a unitless (Driver) feature reads when path A has more of it than path B.
PHRASES = {
    'lane': 'keeps closer to a lane centre',
    'speed': 'strays further from the target speed',
    'heading': 'points more along the road',
    'collision': 'comes closer to the other car',
    'dist_road': 'gets further down the road',
    'lat_move': 'moves more sideways',
    'sum_lat_acc': 'has more sideways acceleration',
    'max_lat_acc': 'has a harder sideways jolt',
    'sum_ang_acc': 'has more turning acceleration',
    'max_ang_acc': 'has a harder turning jolt',
    'min_speed': 'keeps a higher lowest speed',
    'min_dist': 'keeps further from the other car at its closest',
}


@dataclass(frozen=True)
class Difference:
    """One feature on which the paths differ: A's and B's value and its kind."""

    name: str
    a: float
    b: float
    kind: str

    @property
    def delta(self) -> float:
        """Return A minus B."""
        return self.a - self.b


def feature_kinds(names: Sequence[str], environment: str) -> dict[str, str]:
    """
    Return the kind of each feature for an environment (``lattice``, ``map``, ``driver``...).

    Grid environments measure metres inside zones and the time last (named ``time``); any
    other environment's features are unitless scores.
    """
    if environment in ('lattice', 'map'):
        return {n: ('seconds' if n == 'time' else 'metres') for n in names}
    return dict.fromkeys(names, 'score')


def vector_of(names: Sequence[str], features: Mapping[str, float]) -> np.ndarray:
    """
    Return a summary's ``{name: value}`` (its non-zero features) as a full feature vector.

    Raises ``ValueError`` for a non-mapping or names the scenario does not have.
    """
    if not isinstance(features, Mapping):
        raise ValueError('summary features must be a mapping of name to value')
    unknown = sorted(set(features) - set(names))
    if unknown:
        raise ValueError(f'summary names unknown features {unknown}')
    return np.array([float(features.get(n, 0.0)) for n in names])


def _tolerance(kind: str) -> float:
    return 0.5 if kind in ('metres', 'seconds') else 5e-3


def differences(names: Sequence[str], features_a: Sequence[float], features_b: Sequence[float],
                kinds: Mapping[str, str]) -> list[Difference]:
    """
    Return the features that differ, largest first (zones before the time, as people read).

    Raises ``ValueError`` when the vectors do not match the names or hold non-finite values.
    """
    fa = np.asarray(features_a, dtype=float).reshape(-1)
    fb = np.asarray(features_b, dtype=float).reshape(-1)
    if fa.shape != fb.shape or fa.shape[0] != len(names):
        raise ValueError(f'expected {len(names)} features for A and B, got {fa.shape[0]} and '
                         f'{fb.shape[0]}')
    if not (np.all(np.isfinite(fa)) and np.all(np.isfinite(fb))):
        raise ValueError('features must be finite')
    out = []
    for n, a, b in zip(names, fa, fb):
        kind = kinds.get(n, 'score')
        if kind not in KINDS:
            raise ValueError(f'unknown feature kind {kind!r} for {n!r}; expected {KINDS}')
        if abs(a - b) >= _tolerance(kind):
            out.append(Difference(n, float(a), float(b), kind))
    order = {'metres': 0, 'score': 0, 'seconds': 1}
    return sorted(out, key=lambda d: (order[d.kind], -abs(d.delta), -d.delta))


def _amount(value: float, unit: str) -> str:
    v = abs(value)
    text = f'{v:.0f}' if v >= 10 else f'{v:.1f}'.rstrip('0').rstrip('.')
    return f'{text} {unit}'


def label_of(name: str, labels: Optional[Mapping[str, str]] = None) -> str:
    """Return a zone's display name: its scenario ``label``, else its id in plain words."""
    given = (labels or {}).get(name)
    return str(given) if given else name.replace('_', ' ')


def phrase(d: Difference, labels: Optional[Mapping[str, str]] = None) -> tuple[str, str]:
    """
    Word one difference: ``(subject, text)``, the subject being ``A`` or ``B``.

    Distances and times read from A's side (``drives 120 m more``); a unitless feature reads
    from the side that has more of it, with both values.
    """
    more = d.delta > 0
    if d.kind == 'metres':
        return 'A', (f"drives {_amount(d.delta, 'm')} {'more' if more else 'less'} through "
                     f'{label_of(d.name, labels)}')
    if d.kind == 'seconds':
        return 'A', f"takes {_amount(d.delta, 's')} {'more' if more else 'less'}"
    subject, hi, lo = ('A', d.a, d.b) if more else ('B', d.b, d.a)
    base = PHRASES.get(d.name, f'has more {d.name}')
    return subject, f'{base} ({d.name} {hi:.2f} vs {lo:.2f})'


def _join(names: Sequence[str]) -> str:
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"


def _join_labels(labels: Sequence[str]) -> str:
    """Join display names, sharing a common base: ``top aisle (left and middle)``."""
    parts = [(t[:t.index(' (')], t[t.index(' (') + 2:-1]) if t.endswith(')') and ' (' in t
             else (t, '') for t in labels]
    out: list[str] = []
    k = 0
    while k < len(parts):
        base, part = parts[k]
        same = [p for b, p in parts[k:] if b == base and p]
        run = 0
        while k + run < len(parts) and parts[k + run][0] == base and parts[k + run][1]:
            run += 1
        if run > 1:
            out.append(f'{base} ({_join(same[:run])})')
            k += run
        else:
            out.append(labels[k])
            k += 1
    return _join(out)


def _items(diffs: Sequence[Difference],
           labels: Optional[Mapping[str, str]]) -> list[tuple[str, str]]:
    """
    Phrase each difference; zones with the same change share one phrase.

    A shared phrase says the change per zone and in all (``40 m more through each of X and
    Y, 80 m more in all``), so it never reads as one total spread over several zones.
    """
    zones: dict[float, list[str]] = {}
    for d in diffs:
        if d.kind == 'metres':
            zones.setdefault(round(d.delta, 1), []).append(label_of(d.name, labels))
    items, said, verb = [], set(), 'drives '
    for d in diffs:
        if d.kind != 'metres':
            items.append(phrase(d, labels))
            continue
        key = round(d.delta, 1)
        if key in said:
            continue
        said.add(key)
        more = 'more' if key > 0 else 'less'
        where = zones[key]
        text = f"{verb}{_amount(key, 'm')} {more} through {_join(where)}"
        if len(where) > 1:
            text = (f"{verb}{_amount(key, 'm')} {more} through each of {_join_labels(where)}, "
                    f"{_amount(key * len(where), 'm')} {more} in all")
        items.append(('A', text))
        verb = ''
    return items


def describe(names: Sequence[str], features_a: Sequence[float], features_b: Sequence[float],
             kinds: Mapping[str, str], labels: Optional[Mapping[str, str]] = None) -> str:
    """
    Return how the paths differ, every one said: ``A drives 120 m more ...; takes 20 s less``.

    Zones are named by their display names (``labels``, from the scenario's ``label:``).
    Consecutive phrases about the same path share its letter; nothing is left out.
    """
    diffs = differences(names, features_a, features_b, kinds)
    if not diffs:
        return 'A and B score the same on every feature'
    groups: list[tuple[str, list[str]]] = []
    for subject, text in _items(diffs, labels):
        if groups and groups[-1][0] == subject:
            groups[-1][1].append(text)
        else:
            groups.append((subject, [text]))
    return '. '.join(f"{subject} {'; '.join(texts)}" for subject, texts in groups)


def zones_that_differ(names: Sequence[str], features_a: Sequence[float],
                      features_b: Sequence[float], kinds: Mapping[str, str]) -> list[str]:
    """Return the names of the zones (``metres`` features) where the paths differ."""
    return [d.name for d in differences(names, features_a, features_b, kinds)
            if d.kind == 'metres']
