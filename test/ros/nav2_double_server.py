"""
A Nav2 test double: ``follow_path`` and ``compute_path_to_pose`` action servers, one process.

Run by ``test_nav2_handoff.py`` with the test-only ``nav2_msgs`` (``nav2_double.py`` builds it
into a cache folder) on its paths::

    python nav2_double_server.py --follow succeed|abort|reject [--feedback 3] [--offset 0.0]

``succeed`` sends ``--feedback`` feedbacks and succeeds; ``abort`` aborts with error code 404
(PATIENCE_EXCEEDED) and a message; ``reject`` rejects every goal. ComputePathToPose answers a
straight line from start to goal, shifted sideways by ``--offset`` metres.
"""

import argparse
import time

from geometry_msgs.msg import PoseStamped
from nav2_msgs.action import ComputePathToPose, FollowPath
from nav_msgs.msg import Path
import rclpy
from rclpy.action import ActionServer, GoalResponse
from rclpy.node import Node


class Nav2Double(Node):
    """Both servers, with the behaviour of ``args``."""

    def __init__(self, args):
        super().__init__('nav2_double')
        self.args = args
        ActionServer(self, FollowPath, 'follow_path', self.follow,
                     goal_callback=lambda g: GoalResponse.REJECT if args.follow == 'reject'
                     else GoalResponse.ACCEPT)
        ActionServer(self, ComputePathToPose, 'compute_path_to_pose', self.compute)

    def follow(self, gh):
        n = len(gh.request.path.poses)
        for k in range(self.args.feedback):
            gh.publish_feedback(FollowPath.Feedback(distance_to_goal=float(n - k), speed=0.5))
            time.sleep(0.02)
        res = FollowPath.Result()
        if self.args.follow == 'abort':
            res.error_code, res.error_msg = FollowPath.Result.PATIENCE_EXCEEDED, 'stuck (double)'
            gh.abort()
            return res
        gh.succeed()
        return res

    def compute(self, gh):
        g = gh.request
        a, b = g.start.pose.position, g.goal.pose.position
        path = Path()
        path.header.frame_id = g.goal.header.frame_id
        for t in [k / 20 for k in range(21)]:
            p = PoseStamped()
            p.header.frame_id = path.header.frame_id
            p.pose.position.x = a.x + t * (b.x - a.x)
            p.pose.position.y = a.y + t * (b.y - a.y) + self.args.offset
            p.pose.orientation.w = 1.0
            path.poses.append(p)
        gh.succeed()
        return ComputePathToPose.Result(path=path)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--follow', default='succeed', choices=('succeed', 'abort', 'reject'))
    ap.add_argument('--feedback', type=int, default=3)
    ap.add_argument('--offset', type=float, default=0.0)
    args, ros_args = ap.parse_known_args()
    rclpy.init(args=ros_args)
    node = Nav2Double(args)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
