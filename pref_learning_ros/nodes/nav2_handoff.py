"""
Nav2 hand-off node (optional): the learned path to Nav2's own actions.

``mode: follow`` sends the latest path on ``path_topic`` (``plan``; ``preferred_plan`` on a map
scenario) to Nav2's controller as a ``nav2_msgs/action/FollowPath`` goal. ``mode: compare``
asks Nav2's planner for a path between the same start and goal with ``ComputePathToPose`` and
compares it with that path (the check that the preference mask works on the user's own planner):
the gap, in metres, from each pose of Nav2's path to our path (as a polyline), mean and max, and
whether the max is within ``tolerance``. A hand-off starts when the learner's ``query/status``
says ``done`` (``on_done``) or on the ``~/hand_off`` service (``std_srvs/Trigger``); everything
that happens (goal accepted or rejected, feedback, succeeded, aborted with Nav2's error code, no
server) is said on ``~/status`` (latched one-line YAML).

``nav2_msgs`` is imported only here and only when present (it comes with Nav2; it is not on
PyPI): without it the node stops with one line saying so.
"""

from __future__ import annotations

from typing import Any, Optional

from msg_adapters import msg_to_poses, status_line
from nav_msgs.msg import Path as PathMsg
import numpy as np
from rclpy.action import ActionClient
from std_msgs.msg import String
from std_srvs.srv import Trigger
import yaml

from .common import choice_param, describe, GuardedNode, LATCHED, run_node
from .guard import StartupError

NO_NAV2 = ('nav2_msgs is not installed (it comes with Nav2, not from PyPI): the Nav2 hand-off '
           'has nothing to talk to')


def path_gap(ours: np.ndarray, theirs: np.ndarray) -> tuple[float, float]:
    """Return (mean, max) distance from each (x, y) of ``theirs`` to our polyline ``ours``."""
    a = np.asarray(ours, float)[:, :2]
    b = np.asarray(theirs, float)[:, :2]
    if len(a) == 1:
        d = np.sqrt(((b - a[0]) ** 2).sum(-1))
        return float(d.mean()), float(d.max())
    p0, seg = a[:-1], a[1:] - a[:-1]                     # segments p0 + t * seg, t in [0, 1]
    length2 = np.maximum((seg ** 2).sum(-1), 1e-18)
    t = np.clip(((b[:, None, :] - p0[None]) * seg[None]).sum(-1) / length2, 0.0, 1.0)
    near = p0[None] + t[..., None] * seg[None]
    d = np.sqrt(((b[:, None, :] - near) ** 2).sum(-1)).min(axis=1)
    return float(d.mean()), float(d.max())


class Nav2Handoff(GuardedNode):
    """One hand-off at a time to ``FollowPath`` or ``ComputePathToPose``."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('nav2_handoff', **kwargs)
        try:
            from nav2_msgs.action import ComputePathToPose, FollowPath
        except ImportError:
            raise StartupError(NO_NAV2) from None
        dp = self.declare_parameter
        self.mode = choice_param(self, 'mode', 'follow', ('follow', 'compare'),
                                 'follow: FollowPath the learned path; compare: '
                                 'ComputePathToPose and compare')
        self.path_topic = dp('path_topic', 'plan', describe(
            'the learned path (plan; preferred_plan on a map scenario)', read_only=True)).value
        self.on_done = dp('on_done', True, describe(
            'hand off when query/status says done', read_only=True)).value
        action = dp('action_name', 'follow_path' if self.mode == 'follow' else
                    'compute_path_to_pose', describe('Nav2 action server name',
                                                     read_only=True)).value
        self.ids = {k: dp(k, v, describe(f'{k} of the Nav2 goal', read_only=True)).value
                    for k, v in (('controller_id', ''), ('goal_checker_id', ''),
                                 ('progress_checker_id', ''), ('planner_id', ''))}
        self.server_timeout = dp('server_timeout', 5.0, describe(
            'seconds to wait for the Nav2 server', lo=0.0, hi=600.0, read_only=True)).value
        self.tolerance = dp('tolerance', 0.5, describe(
            'compare: largest gap (m) that still agrees', lo=0.0, hi=1e6, read_only=True)).value
        self.Action = FollowPath if self.mode == 'follow' else ComputePathToPose
        self.client = ActionClient(self, self.Action, action)
        self.path: Optional[PathMsg] = None
        self.busy = False
        self.sent = 0
        self.feedback = 0
        self._done_seen = False
        self.status_pub = self.create_publisher(String, '~/status', LATCHED)
        self.create_subscription(PathMsg, self.path_topic, self.on_path, LATCHED)
        self.create_subscription(String, 'query/status', self.on_learner, LATCHED)
        self.create_service(Trigger, '~/hand_off', self.on_trigger)
        self._status('ready')

    def _status(self, event: str, **fields: Any) -> None:
        self.last = {'event': event, 'mode': self.mode, 'server': self.client._action_name,
                     'sent': self.sent, 'feedback': self.feedback, **fields}
        self.status_pub.publish(status_line(self.last))
        text = f'{event}: {fields}' if fields else event
        if event in ('no server', 'rejected', 'aborted', 'refused'):
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    def on_path(self, msg: PathMsg) -> None:
        self.path = msg

    def on_learner(self, msg: String) -> None:
        try:
            state = (yaml.safe_load(msg.data) or {}).get('state')
        except (yaml.YAMLError, AttributeError):
            return
        if state == 'done' and self.on_done and not self._done_seen:
            self._done_seen = True
            ok, why = self.hand_off()
            if not ok:
                self._status('refused', reason=why)

    def on_trigger(self, request: Any, response: Any) -> Any:
        response.success, response.message = self.hand_off()
        if not response.success:
            self._status('refused', reason=response.message)
        return response

    def hand_off(self) -> tuple[bool, str]:
        """Send the latest path to Nav2; return (sent, what happened or why not)."""
        if self.busy:
            return False, 'a hand-off is already running'
        if self.path is None or len(self.path.poses) < 2:
            return False, f'no path on {self.path_topic} yet'
        if not self.client.wait_for_server(timeout_sec=self.server_timeout):
            self._status('no server', reason=f'no {self.Action.__name__} action server on '
                         f'{self.client._action_name} (waited {self.server_timeout:g} s)')
            return False, self.last['reason']
        self.busy, self.sent = True, self.sent + 1
        fut = self.client.send_goal_async(self._goal(), feedback_callback=self.on_feedback)
        fut.add_done_callback(self.on_goal_response)
        return True, (f'sent a {self.Action.__name__} goal ({len(self.path.poses)} poses) to '
                      f'{self.client._action_name}')

    def _goal(self) -> Any:
        p = self.path
        if self.mode == 'follow':
            return self.Action.Goal(path=p, controller_id=self.ids['controller_id'],
                                    goal_checker_id=self.ids['goal_checker_id'],
                                    progress_checker_id=self.ids['progress_checker_id'])
        start, goal = p.poses[0], p.poses[-1]
        start.header.frame_id = goal.header.frame_id = p.header.frame_id
        return self.Action.Goal(start=start, goal=goal, planner_id=self.ids['planner_id'],
                                use_start=True)

    def on_feedback(self, msg: Any) -> None:
        self.feedback += 1
        fb = msg.feedback
        self._status('feedback', distance_to_goal=round(float(fb.distance_to_goal), 3),
                     speed=round(float(fb.speed), 3))

    def on_goal_response(self, fut: Any) -> None:
        gh = fut.result()
        if not gh.accepted:
            self.busy = False
            self._status('rejected', reason=f'{self.client._action_name} rejected the goal')
            return
        self._status('accepted')
        gh.get_result_async().add_done_callback(self.on_result)

    def on_result(self, fut: Any) -> None:
        from action_msgs.msg import GoalStatus
        self.busy = False
        res = fut.result()
        r = res.result
        if res.status != GoalStatus.STATUS_SUCCEEDED:
            self._status('aborted' if res.status == GoalStatus.STATUS_ABORTED else 'canceled',
                         error_code=int(r.error_code), error_msg=r.error_msg)
            return
        if self.mode == 'follow':
            self._status('succeeded')
            return
        ours, theirs = msg_to_poses(self.path)[0], msg_to_poses(r.path)[0]
        if len(theirs) == 0:
            self._status('aborted', error_code=int(r.error_code), error_msg='empty path')
            return
        mean, worst = path_gap(ours, theirs)
        self._status('succeeded', nav2_poses=len(theirs), gap_mean_m=round(mean, 3),
                     gap_max_m=round(worst, 3), agrees=bool(worst <= self.tolerance))


def main(args: Optional[list[str]] = None) -> None:
    run_node(Nav2Handoff, args)


if __name__ == '__main__':
    main()
