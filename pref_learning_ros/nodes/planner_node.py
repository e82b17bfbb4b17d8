"""
Planner node: optimal paths and features for given weights, on one scenario.

Serves ``planner/request`` (many weights at once; the reply carries the request id and this
node's name, so several planners can serve one learner) and publishes the optimal path of the
latest ``weights`` on ``plan`` (latched), its features on ``plan/features``, and the situation:
the scenario's grid on ``~/map`` (lattice scenarios) or the other, human-driven car's trajectory
on ``plan/other_agent`` with a stamp per pose (Driver scenarios).
"""

from __future__ import annotations

from typing import Any, Optional

from msg_adapters import (decode_request, encode_error, encode_reply, grid_to_msg, matrix_to_msg,
                          msg_to_matrix, path_to_msg, request_label_id, status_line)
from msg_adapters.limits import MAX_REQUEST_ROWS, MAX_ROWS
from msg_adapters.path_bytes import path_to_bytes
from msg_adapters.paths import stamp_to_ns
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
from pref_learning_ros.core.model import check_weights, Path
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.environments.map.drawing import drawable_grid
from std_msgs.msg import Float64MultiArray, String

from .common import describe, guarded, GuardedNode, LATCHED, run_node, trusted, VOLATILE
from .guard import StatusPacer
from .nav_outputs import MapInput
from .nav_pairs import pair_of_label
from .planner_service import add_planner_service


class PlannerNode(GuardedNode):
    """Thin wrapper: messages in, ``LatticePlanner.optimal_paths`` out."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('planner', **kwargs)
        name = self.declare_parameter('scenario', 'mobile-s', describe(
            'bundled scenario name or path to a scenario file', read_only=True)).value
        pair = self.declare_parameter('start_goal_pair', 0, describe(
            'index of the start-goal pair to plan for', lo=0, hi=1023, integer=True,
            read_only=True)).value
        self.frame_id = self.declare_parameter('frame_id', 'map', describe(
            'frame of the published paths and map', read_only=True)).value
        rows_help = ('larger planner requests are refused with an error reply (one request '
                     'blocks the planner about 0.5 ms per row)')
        self.max_request_rows = self.declare_parameter('max_request_rows', MAX_REQUEST_ROWS,
                                                       describe(rows_help, lo=1, hi=MAX_ROWS,
                                                                integer=True,
                                                                read_only=True)).value
        self.scenario = load_scenario(name)
        self.planner = self.scenario.planner(int(pair))
        self.names = self.scenario.feature_names
        self.planner_name = self.get_fully_qualified_name()
        self.served = 0
        self.planned = 0
        self.rejected = 0

        self.reply_pub = self.create_publisher(Float64MultiArray, 'planner/reply', VOLATILE)
        self.plan_pub = self.create_publisher(PathMsg, 'plan', LATCHED)
        self.plan_features_pub = self.create_publisher(Float64MultiArray, 'plan/features',
                                                       LATCHED)
        self.map_pub = self.create_publisher(OccupancyGrid, '~/map', LATCHED)
        self.status_pub = self.create_publisher(String, '~/status', LATCHED)
        self._pacer = StatusPacer(self, self._status_rejected, self.get_logger().warning)
        self.request_sub = self.create_subscription(Float64MultiArray, 'planner/request',
                                                    self.on_request, VOLATILE)
        self.weights_sub = self.create_subscription(Float64MultiArray, 'weights',
                                                    self.on_weights, LATCHED)
        now = self.get_clock().now().to_msg()
        lat = getattr(self.scenario, 'lattice', None)
        if lat is not None:
            self.map_pub.publish(grid_to_msg(lat.occupied, lat.cell_size, lat.origin,
                                             self.frame_id, now))
        human = getattr(self.scenario, 'human_poses', None)
        if human is not None:          # Driver: the human car, on the robot path's time axis
            other = Path(poses=human, features=np.zeros(self.scenario.dim),
                         times=self.planner.times)
            self.other_pub = self.create_publisher(PathMsg, 'plan/other_agent', LATCHED)
            self.other_pub.publish(path_to_msg(other, now, self.frame_id))
        self.pair = int(pair)
        if self.scenario.environment == 'map':      # a live map (and zone mask) rebuilds it
            self.map_input = MapInput(self, self.scenario, self._on_map, self._reject)
            self._publish_drawable(now)
        self.compute_paths = add_planner_service(self)     # ~/compute_paths, typed
        self._status(event='ready')
        self.get_logger().info(f'planning on {self.scenario.name} pair {pair} '
                               f'({self.scenario.dim} features)')

    def _status(self, **fields: Any) -> None:
        doc = {'planner': self.planner_name, 'scenario': self.scenario.name,
               'served': self.served, 'rejected': self.rejected, **fields}
        self.status_pub.publish(status_line(doc))

    def _planner_for(self, tag: str) -> Any:
        """Return this node's planner, or a robot pair's when the ``weights`` label names one."""
        pair = pair_of_label(tag) if self.scenario.environment == 'map' else None
        if pair is None:
            return self.planner
        key = (id(self.scenario), pair)
        if getattr(self, '_pair_planner', (None,))[0] != key:
            self._pair_planner = (key, self.scenario.planner_for(*pair))
        return self._pair_planner[1]

    def _publish_drawable(self, stamp: Any) -> None:
        """Publish a map scenario's map on ``~/map``, downsampled for the operator's views."""
        cells, res, origin = drawable_grid(self.scenario.grid)
        self.map_pub.publish(grid_to_msg(cells, res, origin, self.frame_id, stamp))

    def _on_map(self, scenario: Any, summary: str) -> None:
        self.scenario, self.planner = scenario, scenario.planner(self.pair)
        self._publish_drawable(self.get_clock().now().to_msg())
        self._status(event='map', map=summary)

    def _reject(self, what: str, reason: str) -> None:
        self.rejected += 1
        self._rejection = (what, reason)
        self._pacer.request(f'rejected {what}: {reason}')   # a burst: one status per 0.1 s

    def _status_rejected(self) -> None:
        what, reason = self._rejection
        self._status(event='rejected', input=what, reason=reason)

    @guarded('planner/request')
    @trusted('planner/request', 'trusted_learners', 'planner/request')
    def on_request(self, msg: Float64MultiArray) -> None:
        """Plan every weight row of a request and reply under the request's id."""
        rid = request_label_id(msg)
        try:
            req = decode_request(msg, self.names, self.max_request_rows)
            paths = self.planner.optimal_paths(req.weights)
        except ValueError as exc:
            self._reject(f"planner/request {rid or '(no id)'}", str(exc))
            if rid is not None:
                self.reply_pub.publish(encode_error(rid, self.planner_name, str(exc)))
            return
        self.reply_pub.publish(encode_reply(req.request_id, self.planner_name, self.names,
                                            paths))
        self.served += 1
        self._status(event='served', request=req.request_id, paths=len(paths))

    @guarded('weights')
    @trusted('weights', 'trusted_learners', 'weights')
    def on_weights(self, msg: Float64MultiArray) -> None:
        """Publish the optimal path of these weights on ``plan`` (and its features)."""
        try:
            tag, _, w = msg_to_matrix(msg, self.names)
            if w.shape[0] != 1:
                raise ValueError(f'expected one weight vector, got {w.shape[0]} rows')
            w = check_weights(w[0], self.scenario.dim)
            path = self._planner_for(tag).optimal_path(w)
        except ValueError as exc:
            self._reject('weights', str(exc))
            return
        stamp = self.get_clock().now().to_msg()
        self.plan_pub.publish(path_to_bytes(path, stamp_to_ns(stamp), self.frame_id))
        self.plan_features_pub.publish(matrix_to_msg(path.features, self.names,
                                                     f'plan {tag}'.strip()))
        self.planned += 1
        self._status(event='planned', weights=tag or 'unlabelled', poses=len(path.poses))


def main(args: Optional[list[str]] = None) -> None:
    run_node(PlannerNode, args)


if __name__ == '__main__':
    main()
