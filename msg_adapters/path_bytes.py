"""
A core ``Path`` as a serialized ``nav_msgs/Path`` (CDR, little endian), built with array ops.

``path_to_msg`` makes one Python message object per pose (tens of ms for a thousand poses), and
serializing that message costs more again; a map query publishes two such paths per answer.
``path_to_bytes`` writes the same message's wire bytes directly: the header, then every
``PoseStamped`` as a fixed record (stamp, the frame string, padding to 8, position and
orientation) filled from numpy columns. ``Publisher.publish`` takes the bytes as they are, and
subscribers receive the message ``path_to_msg`` would have built (same stamps, yaw quaternions,
frames), which ``test/ros/test_path_bytes.py`` checks by deserializing.
"""

from __future__ import annotations

import struct

import numpy as np
from pref_learning_ros.core.model import Path

__all__ = ['path_to_bytes']

_ENCAPSULATION = b'\x00\x01\x00\x00'        # CDR, little endian, no options


def _align(offset: int, n: int) -> int:
    return (offset + n - 1) // n * n


def _string(text: str) -> bytes:
    raw = text.encode() + b'\x00'
    return struct.pack('<I', len(raw)) + raw


def path_to_bytes(path: Path, stamp_ns: int, frame_id: str = 'map') -> bytes:
    """Return the CDR bytes of ``path_to_msg(path, stamp, frame_id)`` (stamp in nanoseconds)."""
    frame = _string(frame_id)
    poses = np.asarray(path.poses, dtype=float).reshape(-1, 3)
    n = poses.shape[0]
    base = int(stamp_ns)
    if path.times is None:
        ns = np.full(n, base, dtype=np.int64)
    else:
        ns = base + np.rint(np.asarray(path.times, float) * 1e9).astype(np.int64)
    head = struct.pack('<iI', base // 1_000_000_000, base % 1_000_000_000) + frame
    head += b'\x00' * (_align(len(head), 4) - len(head)) + struct.pack('<I', n)
    # every pose: stamp (4-aligned), frame string, pad to 8, 7 doubles; after the first pose
    # each record starts 8-aligned, so all but the first have one layout and one stride
    first_doubles = _align(len(head) + 8 + len(frame), 8) - len(head)
    later_doubles = _align(8 + len(frame), 8)
    stride = later_doubles + 56
    size = len(head) + first_doubles + 56 + (n - 1) * stride if n else len(head)
    buf = np.zeros(size, dtype=np.uint8)
    buf[:len(head)] = np.frombuffer(head, np.uint8)
    if n == 0:
        return _ENCAPSULATION + buf.tobytes()
    record = np.dtype({'names': ['sec', 'nsec', 'frame', 'pose'],
                       'formats': ['<i4', '<u4', f'V{len(frame)}', ('<f8', 7)],
                       'offsets': [0, 4, 8, later_doubles], 'itemsize': stride})
    cols = np.zeros((n, 7))
    cols[:, 0], cols[:, 1] = poses[:, 0], poses[:, 1]
    cols[:, 5], cols[:, 6] = np.sin(0.5 * poses[:, 2]), np.cos(0.5 * poses[:, 2])
    sec, nsec = ns // 1_000_000_000, ns % 1_000_000_000
    o = len(head)
    struct.pack_into('<iI', buf, o, int(sec[0]), int(nsec[0]))
    buf[o + 8:o + 8 + len(frame)] = np.frombuffer(frame, np.uint8)
    buf[o + first_doubles:o + first_doubles + 56] = np.frombuffer(cols[0].astype('<f8')
                                                                  .tobytes(), np.uint8)
    if n > 1:
        rest = buf[o + first_doubles + 56:].view(record)
        rest['sec'], rest['nsec'] = sec[1:], nsec[1:]
        rest['frame'] = np.frombuffer(frame, dtype=f'V{len(frame)}')[0]
        rest['pose'] = cols[1:]
    return _ENCAPSULATION + buf.tobytes()
