"""
The Nav2 side of a map session: live map in, start and goal from the robot, results out.

``MapInput`` (planner and learner): the scenario rebuilt from a live ``map``
(``nav_msgs/OccupancyGrid``, transient local as map_server serves it) and, if its geometry is
not the scenario file's, a live ``zone_mask`` read with the scenario's value -> name table.

``NavOutputs`` (learner): ``goal_pose`` (RViz *2D Goal Pose*), ``initialpose`` (*2D Pose
Estimate*) and ``amcl_pose`` set the start-goal pair; a new pair opens a new query context
that keeps every answer (``PairContexts``, which follows the node's learner: a bank or lookahead
method; an MH sample method refuses to start on a map scenario). Latched outputs:
``preference_mask`` (the learned cost mask, map geometry, see ``environments/map/mask.py``),
``preferred_plan`` (the path the estimate prefers, dense, map frame) and ``markers`` (zones
with weights, query A/B, start, goal).
They are published ``OUTPUT_DELAY`` seconds after the latest estimate, so quick answers are not
held up by messages that the next answer would replace at once.

With a session journal, every pair opened and every answer and undo on it is journaled before it
is acknowledged (``environments/map/pair_journal.py``); ``restore`` rebuilds the pairs of a
resumed session, waiting for the live map first when they were planned on one.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Optional

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from msg_adapters import matrix_to_msg
from msg_adapters.markers import (marker_array, query_markers, start_goal_markers,
                                  zone_markers)
from msg_adapters.nav import check_frame, gridmap_to_msg, occupancy_to_gridmap, pose_xy_yaw
from msg_adapters.path_bytes import path_to_bytes
from msg_adapters.paths import stamp_to_ns
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.carry import check_carries
from pref_learning_ros.core.journal import Entry, Journal, JournaledPair, JournalError, PairEntry
from pref_learning_ros.core.model import Path
from pref_learning_ros.environments.map.contexts import PairContexts
from pref_learning_ros.environments.map.mask import preference_mask
from pref_learning_ros.environments.map.pair_journal import (answered, map_key, opened,
                                                             plan_bank, restore, undone)
from pref_learning_ros.environments.map.scenario import MapScenario
from pref_learning_ros.environments.map.search import kernel
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from .common import LATCHED, report_fault, VOLATILE
from .nav_pairs import show_done, weights_label

OUTPUT_DELAY = 0.3            # seconds from an estimate to its mask, plan and markers


def _guard(node: Node, what: str, take: Callable[[Any], None]) -> Callable[[Any], None]:
    """Return ``take`` as a callback that no exception escapes (counted, on the status)."""
    def callback(msg: Any) -> None:
        try:
            take(msg)
        except Exception as exc:  # noqa: B902 - one message must never end the node
            report_fault(node, what, exc)
    return callback


class MapInput:
    """Rebuild a map scenario from ``map`` (and ``zone_mask``); report through callbacks."""

    def __init__(self, node: Node, scenario: MapScenario,
                 rebuilt: Callable[[MapScenario, str], None],
                 rejected: Callable[[str, str], None]):
        self.scenario, self._rebuilt, self._rejected = scenario, rebuilt, rejected
        self.live = False                  # a live map has replaced the scenario file's
        self._mask: Optional[OccupancyGrid] = None
        self._map: Optional[OccupancyGrid] = None
        self.map_sub = node.create_subscription(OccupancyGrid, 'map',
                                                _guard(node, 'map', self.on_map), LATCHED)
        self.mask_sub = node.create_subscription(OccupancyGrid, 'zone_mask',
                                                 _guard(node, 'zone_mask', self.on_mask), LATCHED)

    def on_map(self, msg: OccupancyGrid) -> None:
        self._map = msg
        self._rebuild()

    def on_mask(self, msg: OccupancyGrid) -> None:
        self._mask = msg
        if self._map is not None:
            self._rebuild()

    def _rebuild(self) -> None:
        try:
            grid = occupancy_to_gridmap(self._map)
            live = None if self._mask is None else occupancy_to_gridmap(self._mask)
            scen = self.scenario.with_grid(grid, live_mask=live)   # zones: see with_grid
            for k in range(len(scen.start_goal_pairs)):
                scen.planner(k)                    # the file's pairs must still be reachable
        except ValueError as exc:
            self._rejected('map', f'{exc}; keeping the previous map')
            return
        self.scenario, self.live = scen, True
        self._rebuilt(scen, f'map {grid.width}x{grid.height} at {grid.resolution:g} m, '
                            f'lattice {scen.map_lattice.n_states} states')


class NavOutputs:
    """Start and goal from the robot, query contexts across pairs, mask/plan/markers out."""

    def __init__(self, node: Node, scenario: MapScenario, frame_id: str, pair: int,
                 publish_query: Callable[[Path, Path, int], None],
                 rejected: Callable[[str, str], None], accepted: Callable[[str], None],
                 method: Optional[str] = None, journal: Optional[Journal] = None,
                 failed: Optional[Callable[[str], None]] = None):
        if method is not None:
            check_carries(method)                 # an MH learner cannot follow the robot's pairs
        self.node, self.frame_id = node, frame_id
        self._publish_query, self._rejected, self._accepted = publish_query, rejected, accepted
        if not 0 <= pair < len(scenario.start_goal_pairs):
            raise ValueError(f'start_goal_pair {pair} does not exist in {scenario.name} (it has '
                             f'{len(scenario.start_goal_pairs)})')
        sg = scenario.start_goal_pairs[pair]
        self.start, self.goal = tuple(sg.start), tuple(sg.goal)
        self.contexts: Optional[PairContexts] = None
        self._query_paths: Optional[tuple[Path, Path]] = None
        self._estimate: Optional[np.ndarray] = None
        self.mask_pub = node.create_publisher(OccupancyGrid, 'preference_mask', LATCHED)
        self.plan_pub = node.create_publisher(PathMsg, 'preferred_plan', LATCHED)
        self.markers_pub = node.create_publisher(MarkerArray, 'markers', LATCHED)
        self.goal_sub = node.create_subscription(PoseStamped, 'goal_pose',
                                                 _guard(node, 'goal pose', self.on_goal),
                                                 VOLATILE)
        self.start_sub = node.create_subscription(PoseWithCovarianceStamped, 'initialpose',
                                                  _guard(node, 'start pose', self.on_start),
                                                  VOLATILE)
        self.amcl_sub = node.create_subscription(PoseWithCovarianceStamped, 'amcl_pose',
                                                 _guard(node, 'robot pose',
                                                        self.on_robot_pose), LATCHED)
        self.map_input = MapInput(node, scenario, self._on_new_map, rejected)
        self._timer = node.create_timer(OUTPUT_DELAY, self._flush)
        self._timer.cancel()
        self._session: Optional[tuple] = None      # (weights, bank, learner, history, next id)
        self.journal, self._failed = journal, failed
        self._restoring: list[JournaledPair] = []   # journaled pairs waiting for the live map
        self.pending: Optional[str] = None         # why they wait: answers and poses are refused
        self.refused: Optional[str] = None         # they did not fit: no pair opens any more
        self.last_ack: Optional[str] = None        # the last pair command applied, as status ack
        self._unshown = False                      # restored pairs: show the query on on_session
        self._planner: Optional[tuple] = None     # ((map, start, goal), its planner)
        kernel()                                  # compile (or load) the search now, not at a goal

    @property
    def scenario(self) -> MapScenario:
        return self.map_input.scenario

    @property
    def owns_answers(self) -> bool:
        """Return whether answers go to a robot-given pair rather than the plain session."""
        return self.contexts is not None or (self.pending or self.refused) is not None

    def _on_new_map(self, scen: MapScenario, summary: str) -> None:
        self._accepted(summary)
        if self.pending is not None:
            self._restore_waiting()
        elif self._estimate is not None:
            self.publish(self._estimate, self._query_paths)

    # -- the journal --------------------------------------------------------------------------
    def _write(self, entry: Entry | PairEntry, undone_what: str) -> None:
        """Journal ``entry`` durably before it is applied; ``ValueError`` if it cannot be."""
        if self.journal is None:
            return
        try:
            self.journal.append(entry)
        except OSError as exc:
            raise ValueError(f'the journal cannot be written ({exc}); {undone_what}') from None

    def restore(self, pairs: list[JournaledPair], weights: np.ndarray, bank: Bank, learner: Any,
                next_id: int) -> str:
        """
        Rebuild the journal's robot-given pairs on the resumed plain session; say what happened.

        Raises ``JournalError`` (and keeps nothing) for a pair or line that does not fit. Pairs
        planned on another map than the scenario file's wait, before any live map has come, for
        one (answers and poses are refused meanwhile, ``pending`` says why).
        """
        self._session = (np.asarray(weights), bank, learner, list(learner.history), next_id)
        self._restoring = list(pairs)
        now = map_key(self.scenario)
        if not self.map_input.live and any(p.entry.map_key != now for p in pairs):
            self.pending = (f"the journal's {len(pairs)} robot-given pair(s) were planned on a "
                            f'live map: waiting for it on {self.map_input.map_sub.topic_name} '
                            'to restore them')
            return self.pending
        return self._restore()

    def _restore(self) -> str:
        weights, first, learner, history, next_id = self._session
        c = self._contexts(weights, learner)
        c.seed(first, history, next_id)
        try:
            steps = restore(c, self.scenario, self._restoring)   # JournalError: keep nothing
        except JournalError as exc:
            self.pending, self._restoring = None, []
            self.refused = f'the journal does not fit ({exc}); nothing is asked'
            raise
        n, last = len(self._restoring), self._restoring[-1].entry
        self.contexts, self._restoring, self.pending = c, [], None
        self.start, self.goal = tuple(last.start), tuple(last.goal)
        self._unshown = True
        return f'{n} robot-given pair(s) restored ({steps} answers and undos replayed, ' \
            f'{len(c.answers)} answers kept, asking on pair {c.active})'

    def _restore_waiting(self) -> None:
        """Restore the waiting pairs on the live map that came, or fail naming the misfit."""
        try:
            text = self._restore()
        except JournalError as exc:
            if self._failed is not None:
                self._failed(f'journal {self.journal.path}: {exc}')
            return
        self._unshown = False
        self._accepted(f"resumed the journal's {text}")
        self._ask(self.contexts.current)

    # -- start and goal -----------------------------------------------------------------------
    def _pose(self, msg: Any, pose: Any, what: str) -> tuple[float, float, float]:
        check_frame(msg.header.frame_id, self.frame_id, what)
        x, y, yaw = pose_xy_yaw(pose, what)
        self.scenario.map_lattice.snap(x, y)        # off the map or in an obstacle: a reason
        return x, y, yaw

    def on_robot_pose(self, msg: PoseWithCovarianceStamped) -> None:
        """Take the robot's pose (``amcl_pose``) as the start of the next goal's pair."""
        try:
            self.start = self._pose(msg, msg.pose.pose, 'robot pose')
        except ValueError as exc:
            self._rejected('robot pose', str(exc))

    def on_start(self, msg: PoseWithCovarianceStamped) -> None:
        """Set the start (RViz's 2D Pose Estimate); after a robot goal, ask on the new pair."""
        try:
            start = self._pose(msg, msg.pose.pose, 'start pose')
        except ValueError as exc:
            self._rejected('start pose', str(exc))
            return
        if self.contexts is not None or self.pending is not None:
            self._open(start, self.goal, 'start pose')
            return
        self.start = start
        self._accepted(f'start ({start[0]:.2f}, {start[1]:.2f})')
        self._publish_markers()

    def on_goal(self, msg: PoseStamped) -> None:
        """Validate the goal, plan Ω's weights for the new pair, and ask on it."""
        try:
            x, y, _ = self._pose(msg, msg.pose, 'goal pose')
        except ValueError as exc:
            self._rejected('goal pose', str(exc))
            return
        self._open(self.start, (x, y), 'goal pose')

    def _open(self, start: tuple, goal: tuple, what: str) -> None:
        try:
            if self._session is None:
                raise ValueError('Ω is still being built; send the pose again when it is')
            if self.pending is not None or self.refused is not None:
                raise ValueError(self.pending or self.refused)
            bank = plan_bank(self.scenario, self._session[0], start, goal)
            if self.journal is not None:
                pair = 1 if self.contexts is None else self.contexts.active + 1
                self._write(opened(pair, start, goal, bank, self.scenario, time.time(), what),
                            'the pair is not opened')
        except ValueError as exc:
            self._rejected(what, str(exc))
            return
        self.start, self.goal = start, goal
        x, y = goal
        if self.contexts is None:                 # the first goal: the session's answers so far
            weights, first, learner, history, next_id = self._session
            self.contexts = self._contexts(weights, learner)
            self.contexts.seed(first, history, next_id)
        q = self.contexts.open_context(bank)
        self._accepted(f'new start-goal pair {self.contexts.active}: goal ({x:.2f}, {y:.2f}), '
                       f'{bank.n_paths} distinct paths, {len(self.contexts.answers)} answers kept')
        self._ask(q)

    def on_session(self, weights: np.ndarray, bank: Bank, learner: Any, next_id: int,
                   estimate: np.ndarray, query: Optional[tuple[Path, Path]]) -> None:
        """Follow the plain session (file pair) until a goal arrives; publish its results."""
        if self.contexts is not None:
            if self._unshown:                        # just restored from the journal
                self._unshown = False
                self._ask(self.contexts.current)
            return
        self._session = (np.asarray(weights), bank, learner, list(learner.history), next_id)
        self.publish(estimate, query)

    def on_answer(self, query_id: Optional[int], choice: Optional[int], source: str = '') -> str:
        """
        Journal, then apply an answer (None: undo) on the active robot-given pair.

        ``ValueError`` with the reason, nothing changed: no such query, nothing to undo, the
        journal cannot be written, or the journal's pairs wait to be restored or were refused.
        """
        if self.pending is not None or self.refused is not None:
            raise ValueError(self.pending or self.refused)
        c, now = self.contexts, time.time()
        if choice is None:
            self._write(undone(c, query_id, now, source), 'undo not done')
            last = c.answers[-1].query_id
            self._ask(c.undo(query_id))
            self.last_ack = f'{last}:undo'
            return f'undid the answer to query {last} on pair {c.active}; asking it again'
        self._write(answered(c, query_id, choice, now, source), 'answer not taken')
        self._ask(c.submit(query_id, choice))
        self.last_ack = f"{c.answers[-1].query_id}:{'AB='[choice]}"
        return f'accepted {self.last_ack} on pair {c.active}'

    def _contexts(self, weights: np.ndarray, learner: Any) -> PairContexts:
        """Contexts with the node's limits: ``max_iterations`` per session, threshold per pair."""
        return PairContexts(weights, learner=learner,
                            max_answers=getattr(self.node, 'max_iterations', None),
                            stop_threshold=getattr(self.node, 'stop_threshold', 0.0))

    @property
    def iteration(self) -> Optional[int]:
        """Return the answers of the session once a robot pair is active (None before)."""
        return None if self.contexts is None else len(self.contexts.answers)

    def _ask(self, q) -> None:
        c = self.contexts
        est = c.estimate()
        if q is None:
            self._query_paths = None
            show_done(self.node, c.reason, len(c.answers))
        else:
            b = c.bank
            pa, pb = b.paths[b.path_of[q.i]], b.paths[b.path_of[q.j]]
            self._query_paths = (pa, pb)
            self._publish_query(pa, pb, q.id)
        weights_pub = getattr(self.node, 'weights_pub', None)
        if weights_pub is not None:              # after the query: ``plan`` follows
            weights_pub.publish(matrix_to_msg(est, self.scenario.feature_names, weights_label(
                len(c.answers), c.active, self.start, self.goal)))
        self.publish(est, self._query_paths)

    # -- outputs ------------------------------------------------------------------------------
    def publish(self, estimate: np.ndarray, query: Optional[tuple[Path, Path]]) -> None:
        """Schedule the mask, the preferred plan and the markers for an estimate."""
        self._estimate, self._query_paths = np.asarray(estimate, float), query
        self._timer.reset()

    def _flush(self) -> None:
        self._timer.cancel()
        if self._estimate is None:
            return
        scen, stamp = self.scenario, self.node.get_clock().now().to_msg()
        try:
            mask, _ = preference_mask(scen.map_lattice, self._estimate, scen.mask_costs)
            plan = self.planner().optimal_path(self._estimate)
        except ValueError as exc:
            self._rejected('estimate', str(exc))
            return
        self.mask_pub.publish(gridmap_to_msg(mask, scen.grid, self.frame_id, stamp))
        self.plan_pub.publish(path_to_bytes(plan, stamp_to_ns(stamp), self.frame_id))
        self._publish_markers()

    def planner(self):
        """Return the planner of the current map and pair (kept while both stay the same)."""
        key = (id(self.scenario), self.start, self.goal)
        if self._planner is None or self._planner[0] != key:
            self._planner = (key, self.scenario.planner_for(self.start, self.goal))
        return self._planner[1]

    def _publish_markers(self) -> None:
        scen, stamp = self.scenario, self.node.get_clock().now().to_msg()
        lat = scen.map_lattice
        est = self._estimate if self._estimate is not None else np.zeros(lat.dim)
        nodes = lat.free_nodes
        x, y = scen.grid.local_to_world(*((nodes + 0.5) * lat.step).T)
        mx, my = scen.grid.world_to_cell(x, y)
        zone = scen.zone_of[my, mx]
        centres = [np.column_stack([x[zone == k], y[zone == k]]) for k in range(lat.dim - 1)]
        markers = zone_markers(centres, scen.labels, est[:-1], lat.step, self.frame_id,
                               stamp)
        if self._query_paths is not None:
            markers += query_markers(self._query_paths[0].poses, self._query_paths[1].poses,
                                     self.frame_id, stamp)
        markers += start_goal_markers(self.start, self.goal, self.frame_id, stamp)
        self.markers_pub.publish(marker_array(markers, self.frame_id, stamp))
