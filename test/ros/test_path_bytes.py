"""Paths written as CDR bytes deserialize to the message ``path_to_msg`` builds."""

from builtin_interfaces.msg import Time
from msg_adapters.path_bytes import path_to_bytes
from msg_adapters.paths import path_to_msg, stamp_to_ns
from nav_msgs.msg import Path as PathMsg
import numpy as np
from pref_learning_ros.core.model import Path
import pytest
from rclpy.serialization import deserialize_message


def same(a: PathMsg, b: PathMsg) -> None:
    assert a.header == b.header and len(a.poses) == len(b.poses)
    for p, q in zip(a.poses, b.poses):
        assert p.header == q.header and p.pose.position == q.pose.position
        for f in 'xyzw':
            assert getattr(p.pose.orientation, f) == pytest.approx(
                getattr(q.pose.orientation, f), abs=1e-15)


@pytest.mark.parametrize('frame', ['map', 'm', 'odom_frame_1', ''])
@pytest.mark.parametrize('n', [0, 1, 2, 3, 1500])
@pytest.mark.parametrize('timed', [False, True])
def test_bytes_deserialize_to_the_message_path_to_msg_builds(frame, n, timed):
    rng = np.random.default_rng(n)
    poses = np.column_stack([rng.uniform(-50, 50, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    times = np.cumsum(rng.uniform(0, 0.3, n)) + 1e-10 if timed else None
    p = Path(poses=poses, features=np.ones(2), times=times)
    stamp = Time(sec=1_700_000_000, nanosec=999_999_999)
    got = deserialize_message(path_to_bytes(p, stamp_to_ns(stamp), frame), PathMsg)
    same(got, path_to_msg(p, stamp, frame))
