"""
Size caps on every field a node reads, and the text checks that go with them.

Every adapter checks a message against these caps *before* it converts or parses anything, so
one hostile message costs at most linear time in a bounded size (``docs/threat-model.md``).
"""

from __future__ import annotations

import math
from typing import Any

import yaml

# query/answer: a whole answer such as '123456 undo' fits many times over
MAX_ANSWER_CHARS = 64
# query ids: at most this many decimal digits (an int64 holds 18)
MAX_ID_DIGITS = 18
# a MultiArrayDimension label: a tag, or the feature names joined by commas
MAX_LABEL_CHARS = 4096
# columns (features) of any weights/features matrix
MAX_FEATURES = 256
# rows of any weights/features matrix, and paths in one planner reply
MAX_ROWS = 100_000
# rows a planner serves in one request unless its max_request_rows parameter says otherwise
MAX_REQUEST_ROWS = 1000
# values in any Float64MultiArray (32 MB of float64)
MAX_ARRAY_VALUES = 4_000_000
# poses in one nav_msgs/Path
MAX_PATH_POSES = 100_000
# cells in one OccupancyGrid (4000 x 4000)
MAX_GRID_CELLS = 16_000_000
# query/summary YAML text, and how deeply its [ ] / { } may nest
MAX_SUMMARY_CHARS = 16_384
MAX_YAML_DEPTH = 8
# query/status YAML text (its answer string grows one letter per answer)
MAX_STATUS_CHARS = 262_144
# integers read from YAML: beyond this a float conversion loses digits (or overflows)
MAX_YAML_INT = 2**53
# map-frame coordinates of a pose or a map origin, in metres (a 10,000 km square): beyond, a
# position divided by a planning cell overflows to infinity
MAX_COORD_M = 1e7
# how far a pose's quaternion may be from unit length (RViz, AMCL and Nav2 send unit ones)
QUATERNION_TOL = 0.01
# frame ids and other short names
MAX_NAME_CHARS = 256

_MULTILINE_OK = frozenset('\n\t\r')


def check_text(text: str, what: str, max_chars: int, multiline: bool = False) -> str:
    r"""
    Return ``text`` if it is a ``str`` of at most ``max_chars`` without control characters.

    Control characters are C0 (but ``\\n \\t \\r`` when ``multiline``), DEL and C1. Raises
    ``ValueError`` naming ``what``; the length is checked first, so the cost is bounded.
    """
    if not isinstance(text, str):
        raise ValueError(f'{what} must be text, got {type(text).__name__}')
    if len(text) > max_chars:
        raise ValueError(f'{what} is {len(text)} characters long, at most {max_chars} allowed')
    for k, c in enumerate(text):
        o = ord(c)
        if (o < 32 or 127 <= o < 160) and not (multiline and c in _MULTILINE_OK):
            raise ValueError(f'{what} holds control character {c!r} at position {k}')
    return text


def check_count(count: int, what: str, cap: int) -> int:
    """Return ``count`` as an int if ``0 <= count <= cap``; raise ``ValueError`` otherwise."""
    n = int(count)
    if n < 0 or n > cap:
        raise ValueError(f'{what} is {n}, at most {cap} allowed')
    return n


class _BoundedLoader(yaml.SafeLoader):
    """
    ``SafeLoader`` that refuses aliases (YAML bombs) and collections nested too deeply.

    Flow nesting (``[`` / ``{``) is refused by the scanner itself, as it opens the level one
    too deep: PyYAML's scanner looks ahead over every open flow level, so ``'[' * n`` costs
    quadratic time (0.7 s for 20,000) if it is left to the composer. Block nesting is refused
    by the composer before it recurses.
    """

    max_depth = MAX_YAML_DEPTH

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def fetch_flow_collection_start(self, token_class: Any) -> None:
        if self.flow_level >= self.max_depth:
            raise yaml.YAMLError(f'nests deeper than {self.max_depth} levels')
        super().fetch_flow_collection_start(token_class)

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            raise yaml.YAMLError('aliases (*name) are not accepted')
        nested = self.check_event(yaml.SequenceStartEvent, yaml.MappingStartEvent)
        self._depth += nested
        try:
            if self._depth > self.max_depth:
                raise yaml.YAMLError(f'nests deeper than {self.max_depth} levels')
            return super().compose_node(parent, index)
        finally:
            self._depth -= nested


def _check_plain(value: Any, what: str, depth: int = 0) -> None:
    """Raise ``ValueError`` unless ``value`` is JSON-like with finite, bounded numbers."""
    if value is None or isinstance(value, (bool, str)):
        return
    if isinstance(value, int):
        if abs(value) > MAX_YAML_INT:
            raise ValueError(f'{what} holds an integer beyond +-2**53')
    elif isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f'{what} holds a non-finite number ({value})')
    elif isinstance(value, list):
        for v in value:
            _check_plain(v, what, depth + 1)
    elif isinstance(value, dict):
        for k, v in value.items():
            if not isinstance(k, str):
                raise ValueError(f'{what} has a key that is not text: {k!r:.40}')
            _check_plain(v, what, depth + 1)
    else:
        raise ValueError(f'{what} holds a {type(value).__name__}, not plain YAML data')


def read_yaml(text: Any, what: str, max_chars: int, max_depth: int = MAX_YAML_DEPTH) -> Any:
    """
    Return the YAML document in ``text``, read within bounds; ``ValueError`` says what is wrong.

    The text is capped at ``max_chars`` (control characters but newlines and tabs refused)
    before the parser sees it; aliases and collections nested deeper than ``max_depth`` are
    refused while composing, so neither a YAML bomb nor ``'[' * 20000`` costs more than one
    linear pass. The result holds only text, booleans, null, lists, mappings with text keys,
    integers within +-2**53 and finite floats: what JSON can carry (no ``.inf``, no dates).
    """
    text = check_text(text, what, max_chars, multiline=True)
    loader = _BoundedLoader(text)
    loader.max_depth = max_depth
    try:
        doc = loader.get_single_data()
    except (yaml.YAMLError, ValueError, RecursionError, OverflowError) as exc:
        raise ValueError(f"{what} is not YAML: {' '.join(str(exc).split())[:200]}") from None
    finally:
        loader.dispose()
    _check_plain(doc, what)
    return doc


def bounded_int(value: Any, what: str, lo: int = 0, hi: int = MAX_YAML_INT) -> int:
    """Return ``value`` if it is an int (not a bool) in ``lo..hi``; ``ValueError`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f'{what} must be an integer, got {value!r:.40}')
    if not lo <= value <= hi:
        raise ValueError(f'{what} is {value}, not in {lo}..{hi}')
    return value


def finite_float(value: Any, what: str) -> float:
    """Return ``value`` as a float if it is a finite number (not a bool); ``ValueError``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f'{what} must be a number, got {value!r:.40}')
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f'{what} must be finite, got {out}')
    return out
