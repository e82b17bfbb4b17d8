"""
Hypothesis strategies of hostile messages for every node subscription (F1-F8 of issue 11).

Shared by ``test_fuzz.py`` (>= 2,000 messages per subscription) and ``scripts/stress.py``
(>= 10,000). Each strategy mixes structured attacks with random junk; ``drive`` feeds one
strategy to one callback in seeded batches and counts what it delivered.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from hypothesis import given, HealthCheck, Phase, settings, strategies as st
import msg_adapters as ma
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String
import yaml

FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                   st.sampled_from([0.0, 1.0, -1.0, 1e308, 0.5]))
# bulk values: hypothesis draws a recipe (seed, flavour), numpy expands it (fast)
VALUES = st.tuples(st.integers(0, 2**32 - 1),
                   st.sampled_from(['normal', 'nan', 'inf', 'huge', 'zero', 'tiny']))


def values(recipe: tuple[int, str], n: int) -> np.ndarray:
    """Return ``n`` float64 values of a recipe: normal, with a NaN / inf, huge, zero, tiny."""
    seed, flavour = recipe
    rng = np.random.default_rng(seed)
    v = rng.normal(0.0, 10.0, n)
    if n and flavour in ('nan', 'inf'):
        v[rng.integers(n)] = np.nan if flavour == 'nan' else -np.inf
    elif flavour == 'huge':
        v *= 1e300
    elif flavour == 'zero':
        v[:] = 0.0
    elif flavour == 'tiny':
        v *= 1e-310
    return v


TEXT = st.text(max_size=60)
CONTROL = st.sampled_from([chr(c) for c in range(32)] + ['\x7f', '\x85', '\u2028'])
# labels: random, the label grammars, F3's odd digits, long digit strings, control characters
LABELS = st.one_of(
    TEXT,
    st.sampled_from(['', 'query', 'query \u00b2', 'query ', 'request', 'reply', 'error',
                     'query 1 2', 'query -1', 'query 0x1']),
    st.integers(0, 5000).map(lambda n: 'query ' + '9' * n),
    st.tuples(st.sampled_from(['query ', 'request ', 'reply ', 'error ']),
              st.integers(0, 10**20), CONTROL).map(lambda t: f'{t[0]}{t[1]}{t[2]}'),
)


def _dims(draw: Any, k: int) -> list[MultiArrayDimension]:
    return [MultiArrayDimension(label=draw(LABELS),
                                size=draw(st.one_of(st.integers(0, 8),
                                                    st.integers(0, 2**32 - 1))),
                                stride=draw(st.integers(0, 2**32 - 1)))
            for _ in range(k)]


@st.composite
def junk_arrays(draw: Any) -> Float64MultiArray:
    """Return a random ``Float64MultiArray``: any layout, any labels, few values."""
    msg = Float64MultiArray()
    msg.layout.dim = _dims(draw, draw(st.integers(0, 5)))
    msg.layout.data_offset = draw(st.sampled_from([0, 0, 0, 1, 2**31]))
    msg.data = values(draw(VALUES), draw(st.integers(0, 40))).tolist()
    return msg


@st.composite
def matrices(draw: Any, names: Sequence[str], tags: Any) -> Float64MultiArray:
    """Return a well-laid-out matrix with a hostile tag, shape or values."""
    rows = draw(st.integers(0, 4))
    width = draw(st.sampled_from([len(names), len(names), len(names) - 1, len(names) + 1]))
    v = values(draw(VALUES), rows * width).reshape(rows, width)
    use = list(names)[:width] + [f'x{k}' for k in range(width - len(names))]
    msg = ma.matrix_to_msg(np.zeros((rows, width)), use)
    msg.layout.dim[0].label = draw(tags)
    msg.data = v.ravel().tolist()
    return msg


def answers(current: Callable[[], int]) -> Any:
    """
    Return hostile ``query/answer`` texts that can never apply to the open query.

    F1 (long runs of spaces), F9-style NUL tails, control characters, grammar near-misses and
    ids of other queries. A text that would apply (no id, or the open id) is moved to a
    stale id by ``not_applicable``: the fuzz checks that junk changes nothing, not that
    ``A`` is an answer.
    """
    words = st.sampled_from(['A', 'B', 'a', 'same', '=', 'undo', 'UNDO', 'C', 'AB', '', ':',
                             'yes', '{data: A}', 'A\x00junk'])
    grammar = st.tuples(st.one_of(st.integers(0, 50), st.integers(0, 10**25)),
                        st.sampled_from([':', ' ', '::', ' : ', '\t', '', ' :: ']),
                        words).map(lambda t: f'{t[0]}{t[1]}{t[2]}')
    return st.one_of(
        st.integers(0, 70_000).map(lambda n: '1' + ' ' * n + 'x'),          # F1
        st.tuples(words, CONTROL, TEXT).map(lambda t: ''.join(t)),          # F9 / controls
        grammar, TEXT, words,
        st.binary(max_size=80).map(lambda b: b.decode('latin-1')),
        st.integers(1, 200_000).map(lambda n: 'A' * n),
    ).map(lambda text: not_applicable(text, current()))


def not_applicable(text: str, current: int) -> str:
    r"""
    Return ``text``, or a stale-id version of it if it would apply to query ``current``.

    Over DDS rclpy cuts a string at its first NUL (F9), so ``'A\x00junk'`` arrives as ``A``:
    no node can see that, and the text is judged as it will arrive.
    """
    for seen in (text, text.split('\x00', 1)[0]):
        try:
            a = ma.parse_answer(seen)
        except ValueError:
            continue
        if a.query_id is None or a.query_id == current:
            return f'{current + 1000}:{a.word}'
    return text


@st.composite
def replies(draw: Any, template: Float64MultiArray, names: Sequence[str]) -> Float64MultiArray:
    """Return a planner reply mutated from a valid one (F2 and friends), or junk."""
    kind = draw(st.sampled_from(['width', 'truncate', 'nan', 'counts', 'names', 'huge',
                                 'label', 'error', 'junk']))
    if kind == 'junk':
        return draw(junk_arrays())
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=d.label, size=d.size, stride=d.stride)
                      for d in template.layout.dim]
    data = list(template.data)
    dims = msg.layout.dim
    n, d = dims[0].size, dims[1].size
    if kind == 'width':                     # F2: the right names, dim[1].size = 1
        dims[1].size, dims[1].stride = 1, 1
        data = data[:n] + data[n * d:]
    elif kind == 'truncate':
        data = data[:-draw(st.integers(1, min(len(data), 9)))]
    elif kind == 'nan':
        data[draw(st.integers(0, n * d - 1))] = draw(st.sampled_from([np.nan, np.inf]))
    elif kind == 'counts':
        bad = draw(st.sampled_from([0.0, -1.0, 1.5, 1e9]))
        data[n * d + draw(st.integers(0, n - 1))] = bad
    elif kind == 'names':
        dims[1].label = ','.join(reversed(list(names)))
    elif kind == 'huge':
        dims[draw(st.integers(0, 3))].size = draw(st.integers(10**6, 2**32 - 1))
    elif kind == 'label':
        dims[0].label = draw(LABELS)
    else:
        rid = dims[0].label.split()[1]
        dims[:] = [MultiArrayDimension(label=f'error {rid} /mallory' + draw(st.sampled_from(
            [': forged', '', ':', ' x y: z'])))]
        data = values(draw(VALUES), draw(st.integers(0, 2))).tolist()
    msg.data = data
    return msg


@st.composite
def requests(draw: Any, names: Sequence[str], big: Float64MultiArray) -> Float64MultiArray:
    """Return a hostile ``planner/request``: F8's 20,000 rows, bad matrices or junk."""
    kind = draw(st.sampled_from(['big', 'matrix', 'junk', 'small']))
    if kind == 'big':
        return big
    if kind == 'junk':
        return draw(junk_arrays())
    tags = st.one_of(LABELS, st.integers(0, 10**6).map(lambda k: f'request fuzz.{k}'))
    msg = draw(matrices(names, tags))
    if kind == 'small' and msg.layout.dim[0].size > 2:
        msg.layout.dim[0].size = 2           # keep the valid-looking ones cheap to plan
    return msg


def weights(names: Sequence[str]) -> Any:
    return st.one_of(junk_arrays(), matrices(names, LABELS))


def features(names: Sequence[str]) -> Any:
    """Return hostile ``query/features``: F3 labels, F4 future ids with valid rows, junk."""
    future = st.integers(2, 10**6).map(lambda k: f'query {k}')
    return st.one_of(junk_arrays(), matrices(names, st.one_of(LABELS, future)))


@st.composite
def summaries(draw: Any, names: Sequence[str]) -> String:
    """Return a hostile ``query/summary``: F5's brackets and stamps, F6's null id, junk YAML."""
    kind = draw(st.sampled_from(['brackets', 'doc', 'text', 'forged']))
    if kind == 'brackets':
        return String(data=draw(st.sampled_from('[{')) * draw(st.integers(1, 20_000)))
    if kind == 'text':
        return String(data=draw(st.text(max_size=200)))
    if kind == 'forged':                      # well-formed, but never with the fuzz features
        f = np.full((2, len(names)), 10.0 + draw(st.integers(0, 9)))
        return ma.query_summary(draw(st.integers(0, 10**6)), 0, 10, names, f[0], f[1],
                                stamp=draw(st.floats(0, 1e9)))
    ids = st.one_of(st.none(), st.booleans(), st.integers(-5, 10**20), TEXT, st.floats())
    doc = {'query_id': draw(ids)}
    if draw(st.booleans()):
        doc['stamp'] = draw(st.one_of(TEXT, FLOATS, st.lists(st.integers(), max_size=2)))
    if draw(st.booleans()):
        doc['state'] = draw(st.sampled_from(['done', 'asking', 7]))
    return String(data=yaml.safe_dump(doc))


@st.composite
def paths(draw: Any) -> PathMsg:
    """Return a ``nav_msgs/Path`` with random (possibly NaN) poses and stamps."""
    msg = PathMsg()
    msg.header.stamp = Time(sec=draw(st.integers(0, 100)), nanosec=draw(st.integers(0, 10)))
    n = draw(st.integers(0, 20))
    v = values(draw(VALUES), 4 * n).reshape(n, 4)
    late = draw(st.sampled_from([0, 0, 1, -1]))
    poses = []
    for k in range(n):
        ps = PoseStamped()
        ps.pose.position.x, ps.pose.position.y = float(v[k, 0]), float(v[k, 1])
        ps.pose.orientation.z, ps.pose.orientation.w = float(v[k, 2]), float(v[k, 3])
        ps.header.stamp = Time(sec=max(0, msg.header.stamp.sec + late * k))
        poses.append(ps)
    msg.poses = poses
    return msg


@st.composite
def grids(draw: Any) -> OccupancyGrid:
    """Return an ``OccupancyGrid``: F5's 0 x 0, sizes that lie, odd resolutions and origins."""
    msg = OccupancyGrid()
    w, h = draw(st.integers(0, 30)), draw(st.integers(0, 30))
    msg.info.width = draw(st.sampled_from([w, w, 2**31]))
    msg.info.height = h
    msg.info.resolution = draw(st.sampled_from([0.1, 1.0, 0.0, -1.0, float('inf'),
                                                float('nan'), 1e-30]))
    msg.info.origin.position.x = draw(FLOATS)
    size = draw(st.sampled_from([w * h, w * h, max(0, w * h - 1), w * h + 3]))
    seed = draw(st.integers(0, 2**32 - 1))
    msg.data = np.random.default_rng(seed).integers(-128, 128, size).astype(np.int8).tolist()
    return msg


# pose coordinates: anything, the tiny map's area (-1..2 x 0.5..2.5 m), and the overflow cases
COORDS = st.one_of(FLOATS, st.floats(-2.0, 3.0), st.sampled_from([1e7, -1e8, 1e300, -1e308,
                                                                  2.0**63, 5e-324]))


@st.composite
def poses(draw: Any, cls: Any) -> Any:
    """Return a ``PoseStamped`` or ``PoseWithCovarianceStamped``: odd frames, values, rotations."""
    msg = cls()
    msg.header.frame_id = draw(st.sampled_from(['map', 'map', '/map', 'odom', '', 'map\x7f']))
    pose = msg.pose.pose if cls is PoseWithCovarianceStamped else msg.pose
    pose.position.x, pose.position.y, pose.position.z = draw(COORDS), draw(COORDS), draw(FLOATS)
    q = pose.orientation
    kind = draw(st.sampled_from(['unit', 'unit', 'raw', 'zero', 'huge', 'nan']))
    if kind == 'unit':
        yaw = draw(st.floats(-10.0, 10.0))
        q.z, q.w = math.sin(yaw / 2), math.cos(yaw / 2)
    elif kind == 'raw':
        q.x, q.y, q.z, q.w = (draw(FLOATS) for _ in range(4))
    elif kind == 'zero':
        q.w = 0.0
    elif kind == 'huge':
        q.z = q.w = 1e308
    else:
        q.w = math.nan
    return msg


@st.composite
def statuses(draw: Any) -> String:
    """Return a hostile ``query/status``: deep brackets, .inf / .nan, huge ints, aliases, junk."""
    kind = draw(st.sampled_from(['brackets', 'numbers', 'alias', 'text', 'doc']))
    if kind == 'brackets':
        return String(data=draw(st.sampled_from('[{')) * draw(st.integers(1, 20_000)))
    if kind == 'numbers':
        key = draw(st.sampled_from(['iteration', 'open_regret', 'max_iterations', 'rejected',
                                    'query_id', 'dropped', 'pair']))
        value = draw(st.sampled_from(['.inf', '-.inf', '.nan', '1e999', '1.0e+400', '-3',
                                      '9' * 30, '9' * 5000, '[1]', '{a: 1}', '2001-01-01',
                                      'true', 'null', '0.25']))
        return String(data=f'{{state: asking, {key}: {value}}}')
    if kind == 'alias':
        n = draw(st.integers(1, 9))
        return String(data='a: &a [x, x]\n' + ''.join(f'b{k}: [*a, *a]\n' for k in range(n)))
    if kind == 'text':
        return String(data=draw(st.text(max_size=200)))
    doc = {'state': draw(st.sampled_from(['asking', 'building', 'done', 7, None])),
           'iteration': draw(st.one_of(st.integers(-5, 10**20), FLOATS, TEXT)),
           'open_regret': draw(st.one_of(FLOATS, st.none(), TEXT))}
    return String(data=yaml.safe_dump(doc))


@st.composite
def maps(draw: Any, width: int, height: int) -> OccupancyGrid:
    """Return a map of a scenario's geometry with a hostile origin, resolution or values."""
    if draw(st.booleans()):
        return draw(grids())
    msg = OccupancyGrid()
    msg.info.width, msg.info.height = width, height
    msg.info.resolution = draw(st.sampled_from([0.05, 0.05, 1e-30, 1e30, 0.0, float('nan')]))
    o = msg.info.origin
    o.position.x, o.position.y = draw(COORDS), draw(COORDS)
    kind = draw(st.sampled_from(['unit', 'raw', 'zero']))
    if kind == 'raw':
        o.orientation.z, o.orientation.w = draw(FLOATS), draw(FLOATS)
    elif kind == 'zero':
        o.orientation.w = 0.0
    seed = draw(st.integers(0, 2**32 - 1))
    cells = np.random.default_rng(seed).choice([-1, 0, 0, 0, 100, 101], width * height)
    msg.data = cells.astype(np.int8).tolist()
    return msg


def keys() -> Any:
    """Return hostile operator keyboard lines."""
    return st.one_of(TEXT, st.integers(0, 70_000).map(lambda n: '1' + ' ' * n + 'x\n'),
                     st.sampled_from(['A\n', '7:B\n', 'same\n', 'undo\n', '\x00\n', '\n']))


def drive(strategy: Any, deliver: Callable[[Any], None], total: int) -> int:
    """
    Feed at least ``total`` messages of ``strategy`` to ``deliver``; return the count.

    One message per hypothesis example, generation only (no shrinking, no example database),
    ``derandomize=True``: the same messages every run, in bounded time. Hypothesis stops a
    run early once it has tried every small case, so the runs repeat (with a new seed offset
    by the run number) until ``total`` messages went in.
    """
    count = [0]
    for rnd in range(1000):
        @settings(max_examples=total - count[0], derandomize=True, deadline=None,
                  database=None, phases=[Phase.generate],
                  suppress_health_check=list(HealthCheck))
        @given(strategy, st.just(rnd))
        def run(msg: Any, _: int) -> None:
            deliver(msg)
            count[0] += 1

        run()
        if count[0] >= total:
            break
    return count[0]
