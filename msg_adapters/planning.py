"""
The learner <-> planner protocol: "optimal paths and features for these weights".

Both directions are ``std_msgs/Float64MultiArray``, the topic contract any planner can speak
without our message package; the same exchange typed is ``ComputePaths`` (``typed.py``).
Every reply names its request, so replies are matched by id, never by arrival order, and a
learner served by several planners simply keeps the first reply per id.

Request (``planner/request``), the labelled 2-D layout of ``arrays.py``::

    dim[0] = {label: 'request <id>', size: n, stride: n * d}
    dim[1] = {label: '<feature names, comma separated>', size: d, stride: d}
    data   = the n weight rows

Reply (``planner/reply``), one message holding all n paths as labelled blocks::

    dim[0] = {label: 'reply <id> <planner>', size: n, stride: len(data)}
    dim[1] = {label: '<feature names>', size: d, stride: d}             block: n x d features
    dim[2] = {label: 'pose_counts', size: n, stride: 1}                 block: n pose counts
    dim[3] = {label: 'poses x,y,yaw,t', size: m, stride: 4}             block: m = sum of counts
    data   = features | pose_counts | poses   (t is NaN for paths without a time axis)

A refusal is a reply with no data and ``dim[0].label = 'error <id> <planner>: <reason>'``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
from pref_learning_ros.core.model import Path
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from .arrays import matrix_to_msg, msg_to_matrix
from .limits import (check_count, check_text, MAX_ARRAY_VALUES, MAX_FEATURES, MAX_LABEL_CHARS,
                     MAX_ROWS)

POSE_LABEL = 'poses x,y,yaw,t'


@dataclass(frozen=True)
class PlanRequest:
    request_id: str
    weights: np.ndarray          # (n, d)


@dataclass(frozen=True)
class PlanReply:
    request_id: str
    planner: str
    paths: tuple[Path, ...]
    error: Optional[str] = None


def _token(value: str, what: str) -> str:
    value = str(value)
    if not value or any(c.isspace() for c in value):
        raise ValueError(f'{what} must be a non-empty string without spaces, got {value!r}')
    return value


def encode_request(request_id: str, weights: np.ndarray,
                   names: Sequence[str]) -> Float64MultiArray:
    return matrix_to_msg(weights, names, f"request {_token(request_id, 'request id')}")


def request_label_id(msg: Float64MultiArray) -> Optional[str]:
    """Return the id a request's label names (to address a refusal), or ``None``."""
    dims = msg.layout.dim
    if not dims or len(dims[0].label) > MAX_LABEL_CHARS:
        return None
    parts = dims[0].label.split()
    if len(parts) == 2 and parts[0] == 'request' and parts[1].isprintable():
        return parts[1]
    return None


def decode_request(msg: Float64MultiArray, names: Sequence[str],
                   max_rows: int = MAX_ROWS) -> PlanRequest:
    """
    Unpack a request; raise ``ValueError`` if malformed (no id, wrong width, NaN, ...).

    A request of more than ``max_rows`` weight rows is refused before any value is read.
    """
    dims = msg.layout.dim
    if dims:
        check_count(dims[0].size, 'request rows', max_rows)
    tag, _, w = msg_to_matrix(msg, names)
    parts = tag.split()
    if len(parts) != 2 or parts[0] != 'request':
        raise ValueError(f"request label must be 'request <id>', got {tag[:60]!r}")
    return PlanRequest(parts[1], w)


def encode_reply(request_id: str, planner: str, names: Sequence[str],
                 paths: Sequence[Path]) -> Float64MultiArray:
    n, d = len(paths), len(names)
    feats = np.array([p.features for p in paths], dtype=float).reshape(n, d)
    counts = np.array([p.poses.shape[0] for p in paths], dtype=float)
    blocks = []
    for p in paths:
        t = p.times if p.times is not None else np.full(p.poses.shape[0], np.nan)
        blocks.append(np.column_stack([p.poses, t]))
    poses = np.concatenate(blocks) if blocks else np.empty((0, 4))
    data = np.concatenate([feats.ravel(), counts, poses.ravel()])
    msg = Float64MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label=f"reply {_token(request_id, 'request id')} "
                                  f"{_token(planner, 'planner name')}",
                            size=n, stride=int(data.size)),
        MultiArrayDimension(label=','.join(names), size=d, stride=d),
        MultiArrayDimension(label='pose_counts', size=n, stride=1),
        MultiArrayDimension(label=POSE_LABEL, size=int(poses.shape[0]), stride=4),
    ]
    msg.data = data.tolist()
    return msg


def encode_error(request_id: str, planner: str, reason: str) -> Float64MultiArray:
    """Build a refusal; the reason is put on one printable line of at most 300 characters."""
    reason = ''.join(c if c.isprintable() else ' ' for c in str(reason)[:300])
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(
        label=f'error {request_id} {planner}: {reason}', size=0, stride=0)]
    return msg


def decode_reply(msg: Float64MultiArray, names: Optional[Sequence[str]] = None) -> PlanReply:
    """Unpack a reply; raises ``ValueError`` saying what is malformed."""
    dims = list(msg.layout.dim)
    if not dims:
        raise ValueError('reply has no layout')
    check_count(len(msg.data), 'reply length', MAX_ARRAY_VALUES)
    for dim in dims[:4]:
        check_text(dim.label, 'reply label', MAX_LABEL_CHARS)
    head = dims[0].label
    if head.startswith('error '):
        ident, _, reason = head[len('error '):].partition(': ')
        parts = ident.split()
        if msg.data:
            raise ValueError('an error reply carries no data')
        if len(parts) != 2:
            raise ValueError(f'malformed error reply label {head!r}')
        return PlanReply(parts[0], parts[1], (), error=reason or 'unspecified')
    parts = head.split()
    if len(parts) != 3 or parts[0] != 'reply':
        raise ValueError(f"reply label must be 'reply <id> <planner>', got {head!r}")
    if len(dims) != 4 or dims[2].label != 'pose_counts' or dims[3].label != POSE_LABEL:
        raise ValueError('reply layout must hold the blocks features, pose_counts, poses')
    n = check_count(dims[0].size, 'reply paths', MAX_ROWS)
    d = check_count(dims[1].size, 'reply features', MAX_FEATURES)
    m = check_count(dims[3].size, 'reply poses', MAX_ARRAY_VALUES // 4)
    got_names = tuple(dims[1].label.split(',')) if dims[1].label else ()
    if names is not None and got_names != tuple(names):
        raise ValueError(f'reply features {got_names[:3]}... do not match the expected '
                         f'{tuple(names)[:3]}... ({len(got_names)} vs {len(names)})')
    if len(got_names) != d or int(dims[1].stride) != d:
        raise ValueError(f'reply layout says {d} features (stride {int(dims[1].stride)}) but '
                         f'labels {len(got_names)}')
    if int(dims[2].size) != n or len(msg.data) != n * d + n + 4 * m:
        raise ValueError(f'reply data holds {len(msg.data)} values, layout says '
                         f'{n * d + n + 4 * m}')
    data = np.asarray(msg.data, dtype=float)
    feats = data[:n * d].reshape(n, d)
    counts = data[n * d:n * d + n]
    poses = data[n * d + n:].reshape(m, 4)
    if not (np.all(np.isfinite(feats)) and np.all(np.isfinite(poses[:, :3]))):
        raise ValueError('reply contains NaN or infinite features or poses')
    if np.any(counts < 1) or np.any(counts != np.round(counts)) or counts.sum() != m:
        raise ValueError('reply pose counts do not add up to the poses block')
    out = []
    lo = 0
    for k in range(n):
        hi = lo + int(counts[k])
        t = poses[lo:hi, 3]
        times = None if np.all(np.isnan(t)) else t
        if times is not None and not np.all(np.isfinite(times)):
            raise ValueError(f'reply path {k} has partly missing times')
        out.append(Path(poses=poses[lo:hi, :3], features=feats[k], times=times))
        lo = hi
    return PlanReply(parts[1], parts[2], tuple(out))
