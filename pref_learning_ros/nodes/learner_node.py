"""
Learner node: builds Ω through the planner, then asks its learner's queries (``method``).

Ω is sampled exactly as ``experiment.run_once`` samples it (``run_streams(seed, run).bank``),
its paths come from any planner node over ``planner/request`` / ``planner/reply``, and every
answer on ``query/answer`` goes through ``Session.submit``. The state follows from Ω and the
answers: parameter ``history`` replays them (all or none), and with a ``session`` name every
accepted answer (and ``undo``, and on a map every robot-given pair and the commands on it) is
journaled before it is acknowledged, so a learner restarted with the same session resumes
exactly where it was (docs/reliability.md).
"""

from __future__ import annotations

import time
from typing import Any, Optional
import uuid

from msg_adapters import (decode_reply, empty_path, encode_request, matrix_to_msg, parse_answer,
                          parse_history, query_summary, stamp_to_sec,
                          status_line)
from msg_adapters.path_bytes import path_to_bytes
from msg_adapters.paths import stamp_to_ns
from nav_msgs.msg import Path as PathMsg
from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.journal import entry_of, JournalError
from pref_learning_ros.core.learning import Answer, Query
from pref_learning_ros.core.model import Path
from pref_learning_ros.core.session import Session
from pref_learning_ros.experiments.simulation import (make_learner, query_paths, run_streams,
                                                      SimulationConfig)
from rclpy.event_handler import SubscriptionEventCallbacks, UnsupportedEventTypeError
from std_msgs.msg import Float64MultiArray, String
import yaml

from .common import (declare_scenario_streams, describe, guarded, GuardedNode, LATCHED,
                     run_node, trusted, VOLATILE)
from .guard import StatusPacer
from .learner_answer import AnswerTaking
from .learner_journal import close_journal, must_resume, open_journal, resume
from .learner_params import ANSWERS, declare_learner_parameters, REPLIES
from .learner_services import add_interfaces
from .learner_support import (EQUAL_ANSWERS, replay_history, RequestPlan, status_doc,
                              waiting_reason)
from .liveness import STATUS_QOS
from .nav_outputs import NavOutputs


class LearnerNode(AnswerTaking, GuardedNode):
    """Bank building, then select -> publish -> wait for an answer -> update, in callbacks."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('learner', **kwargs)
        self.scenario, self.seed, self.run = declare_scenario_streams(
            self, 'bundled scenario name or scenario file (weight space, features, defaults)',
            'run index: Ω is run_streams(seed, run).bank')
        self.cfg = cfg = declare_learner_parameters(self)
        scen = self.scenario
        self.bank_size, self.p = cfg['bank_size'], cfg['p']
        self.method, self.form = cfg['method'], cfg['form']
        self.max_iterations, self.stop_threshold = cfg['max_iterations'], cfg['stop_threshold']
        self.request_block, self.request_timeout = cfg['request_block'], cfg['request_timeout']
        self.planner_name, self.frame_id = cfg['planner_name'], cfg['frame_id']
        self.history_in = parse_history(cfg['history'] or [])   # a bad history refuses to start
        if not 0.5 < self.p <= 1.0:
            raise ValueError(f'parameter p must be in (0.5, 1], got {self.p}')
        self.names = scen.feature_names
        st = run_streams(self.seed, self.run)
        self.selector_seed = st.selector_seed
        self.weights = scen.weight_space.sample(st.bank, self.bank_size)
        self.instance = uuid.uuid4().hex[:8]          # this process's run: changes on restart
        self.plan = RequestPlan(self.instance, self.bank_size, self.request_block,
                                cfg['request_window'], self.request_timeout)
        self.requests = self.plan.rows
        self.replies: dict[str, tuple[Path, ...]] = {}
        self.reply_from: dict[str, str] = {}
        self.bank: Optional[Bank] = None
        self.session: Optional[Session] = None
        self.latencies_ms: list[float] = []
        self.rejected = 0
        self.accepted = 0
        self.heartbeat = 0
        self.ack: Optional[str] = None
        self.failed: Optional[str] = None
        self.waiting: Optional[str] = None
        self._t_build = time.monotonic()
        self._planner_present = False
        self._t_build_status = 0.0
        self._t_first_request: Optional[float] = None
        self.build_s: Optional[float] = None          # first request sent -> Ω built
        self._t_query: Optional[float] = None
        self._last = 'building Ω'
        self.journal = open_journal(self)

        self.request_pub = self.create_publisher(Float64MultiArray, 'planner/request', VOLATILE)
        self.path_a_pub = self.create_publisher(PathMsg, 'query/path_a', LATCHED)
        self.path_b_pub = self.create_publisher(PathMsg, 'query/path_b', LATCHED)
        self.features_pub = self.create_publisher(Float64MultiArray, 'query/features', LATCHED)
        self.summary_pub = self.create_publisher(String, 'query/summary', LATCHED)
        self.status_pub = self.create_publisher(String, 'query/status', STATUS_QOS)
        self._pacer = StatusPacer(self, self._status, self.get_logger().warning)
        self.weights_pub = self.create_publisher(Float64MultiArray, 'weights', LATCHED)
        self.reply_sub = self.create_subscription(Float64MultiArray, 'planner/reply',
                                                  self.on_reply, REPLIES)
        self.answer_sub = self._answer_subscription()
        self.typed = add_interfaces(self)   # ~/answer, ~/undo, ~/status, ~/learn, query/typed
        self.timer = self.create_timer(0.05, self.on_timer)
        self.heartbeat_timer = self.create_timer(cfg['heartbeat_period'], self.on_heartbeat)
        self.nav = None                     # map scenarios: Nav2 inputs and outputs
        if scen.environment == 'map':
            pair = self.declare_parameter(
                'start_goal_pair', self.run % len(scen.start_goal_pairs), describe(
                    'map scenarios: the start-goal pair asked about until a goal_pose arrives',
                    read_only=True, lo=0, hi=len(scen.start_goal_pairs) - 1,
                    integer=True)).value
            self.nav = NavOutputs(self, scen, self.frame_id, pair, self._publish_pair,
                                  self._reject, self._note, self.method, self.journal,
                                  self._fail)
        self._status()
        self.get_logger().info(f'{scen.name}: building Ω of {self.bank_size} weights '
                               f'(seed {self.seed}, run {self.run}) through the planner')

    def _answer_subscription(self) -> Any:
        """Subscribe to answers, counting what the middleware reports lost as ``dropped``."""
        self.dropped = 0

        def lost(info: Any) -> None:
            self.dropped = int(info.total_count)
            self._reject('answers', f'the middleware lost {info.total_count_change} answer(s)')

        try:
            return self.create_subscription(String, 'query/answer', self.on_answer, ANSWERS,
                                            event_callbacks=SubscriptionEventCallbacks(
                                                message_lost=lost))
        except UnsupportedEventTypeError:       # an rmw without the event: no count
            return self.create_subscription(String, 'query/answer', self.on_answer, ANSWERS)

    def destroy_node(self) -> None:
        close_journal(self)                     # releases the session's lock
        super().destroy_node()

    def on_trust_restored(self, topic: str) -> None:
        """Ask the open query again once ``query/answer`` is trusted again (trust.recover)."""
        s = self.session
        if topic == self.answer_sub.topic_name and s is not None and s.current is not None:
            self._publish_query(s.current)

    # -- the journal (nodes/learner_journal.py) ------------------------------------------------
    def _journal(self, kind: str, a: Answer, source: str) -> None:
        if self.journal is not None:
            self.journal.append(entry_of(kind, a, self.bank, time.time(), source))

    # -- status -------------------------------------------------------------------------------
    @property
    def state(self) -> str:
        if self.failed:
            return 'failed'
        if self.waiting:
            return 'waiting'
        if self.session is None:
            return 'building'
        return 'done' if self.session.done else 'asking'

    def _status(self, **extra: Any) -> None:
        doc = status_doc(self)
        doc.update(extra)
        self.status_pub.publish(status_line(doc))

    def _note(self, text: str) -> None:
        self._last = text
        self._status()

    def _fail(self, reason: str) -> None:
        """Stop asking for good: no session, ``state: failed`` with the reason on status."""
        self.session, self.failed = None, reason
        self.get_logger().error(reason)
        self._status()

    def _reject(self, what: str, reason: str) -> None:
        self.rejected += 1
        self._last = f'rejected {what}: {reason}'
        self._pacer.request(self._last)       # a burst of junk: one status per 0.1 s

    @guarded('heartbeat')
    def on_heartbeat(self) -> None:
        """Publish status every period, with the liveness verdict (``waiting`` and why)."""
        self.heartbeat += 1
        s = self.session
        now = time.monotonic()
        reason = waiting_reason(
            now, building=s is None and not self.failed,
            asking=s is not None and not s.done, has_planner=self.request_pub
            .get_subscription_count() > 0, since=max(self._t_build, self.plan.last_progress or 0),
            planner_timeout=self.cfg['planner_timeout'],
            answer_timeout=self.cfg['answer_timeout'], query_opened=self._t_query)
        if reason and reason != self.waiting:
            self.get_logger().warning(f'waiting: {reason}')
        self.waiting = reason
        self._status()

    # -- building Ω ---------------------------------------------------------------------------
    @guarded('planner requests')
    def on_timer(self) -> None:
        """Send the due planner requests: paced, resent after ``request_timeout``."""
        if self.session is not None or self.failed:
            self.timer.cancel()
            return
        present = self.request_pub.get_subscription_count() > 0 or (
            self.typed is not None and self.typed.planners_present())
        if present != self._planner_present:   # the planner timeout counts from the change
            self._planner_present, self._t_build = present, time.monotonic()
        if not present:
            self.get_logger().info('waiting for a planner on planner/request',
                                   throttle_duration_sec=5.0)
            return
        due = self.plan.due(time.monotonic())
        if due and self._t_first_request is None:
            self._t_first_request = time.monotonic()
        for rid in due:
            self.request_pub.publish(encode_request(rid, self.weights[self.requests[rid]],
                                                    self.names))
            if self.typed is not None:                   # planner_services, if any
                self.typed.request(rid, self.weights[self.requests[rid]])

    @guarded('planner reply')
    @trusted('planner/reply', 'trusted_planners', 'planner reply')
    def on_reply(self, msg: Float64MultiArray) -> None:
        try:
            reply = decode_reply(msg, self.names)
        except ValueError as exc:
            self._reject('planner reply', str(exc))
            return
        self.take_reply(reply)

    def take_reply(self, reply: Any) -> None:
        """Take a decoded planner reply (topic or ComputePaths service): first one wins."""
        if reply.request_id not in self.requests:
            return                              # another learner's request: not ours
        if self.planner_name and reply.planner != self.planner_name:
            return
        if reply.request_id in self.replies or self.session is not None:
            self.get_logger().debug(f'late reply {reply.request_id} from {reply.planner}')
            return
        if reply.error is not None:
            self._reject(f'request {reply.request_id}', f'{reply.planner}: {reply.error}')
            return
        rows = self.requests[reply.request_id]
        if len(reply.paths) != rows.stop - rows.start:
            self._reject('planner reply', f'{len(reply.paths)} paths for '
                         f'{rows.stop - rows.start} weights')
            return
        self.replies[reply.request_id] = reply.paths
        self.reply_from[reply.request_id] = reply.planner
        self.plan.reply(reply.request_id, time.monotonic())
        if self.waiting and self.waiting.startswith('no planner'):
            self.waiting = None
        if self.plan.complete:
            self._start()
            return
        self.on_timer()                         # the freed slot takes the next request now
        now = time.monotonic()
        if now - self._t_build_status >= 0.1:   # progress at most 10 times a second
            self._t_build_status = now
            self._status()

    def _start(self) -> None:
        self.build_s = time.monotonic() - (self._t_first_request or time.monotonic())
        paths = [p for rid in self.requests for p in self.replies[rid]]
        try:
            self.bank = Bank.build(self.weights, paths, self.scenario.sense)
        except ValueError as exc:
            self._fail(f'Ω cannot be built from the planner replies: {exc}')
            return
        cfg = SimulationConfig(method=self.method, form=self.form)      # every CLI method
        learner = make_learner(self.scenario, cfg, self.run % len(self.scenario.start_goal_pairs),
                               self.bank, self.p, self.selector_seed)
        self.session = Session(learner, self.max_iterations, self.stop_threshold)
        self.waiting = None
        self._last = f'Ω built: {self.bank.size} weights, {self.bank.n_paths} distinct paths'
        self.get_logger().info(self._last)
        if must_resume(self.journal):
            try:
                self._last += '; ' + resume(self)
            except JournalError as exc:          # never ask on top of a journal that misfits
                self._fail(f'journal {self.journal.path}: {exc}')
                return
            self.get_logger().info(self._last)
        try:                                        # all or nothing: no partial replay
            replayed = replay_history(self.session, self.history_in, self.cfg['history'])
        except ValueError as exc:
            self._fail(str(exc))
            return
        for a in replayed:
            self._journal('answer', a, 'history parameter')
        if self.history_in:
            self._last += f'; replayed {self.session.iteration} answers'
        self._after_answer()

    # -- asking -------------------------------------------------------------------------------
    def _publish_query(self, q: Query) -> None:
        self._publish_pair(*query_paths(self.bank, self.session.learner, q), q.id)

    def _publish_pair(self, pa: Path, pb: Path, q_id: int) -> None:
        stamp = self.get_clock().now().to_msg()
        ns = stamp_to_ns(stamp)               # CDR bytes built with array ops: path_bytes.py
        self.path_a_pub.publish(path_to_bytes(pa, ns, self.frame_id))
        self.path_b_pub.publish(path_to_bytes(pb, ns, self.frame_id))
        self.features_pub.publish(matrix_to_msg([pa.features, pb.features], self.names,
                                                f'query {q_id}'))
        if self.typed is not None:
            self.typed.on_query(pa, pb, q_id, stamp)
        it = self.nav.iteration if self.nav is not None else None    # a robot pair's session
        self.summary_pub.publish(query_summary(
            q_id, self.session.iteration if it is None else it, self.max_iterations,
            self.names, pa.features, pb.features, answer_topic=self.answer_sub.topic_name,
            stamp=stamp_to_sec(stamp), equal_answers=EQUAL_ANSWERS))
        self._t_query = time.monotonic()

    def _after_answer(self, t0: Optional[int] = None) -> None:
        s = self.session
        self.waiting = None
        if s.current is not None:
            self._publish_query(s.current)
            if t0 is not None:
                self.latencies_ms.append(1e-6 * (time.time_ns() - t0))
        else:
            done = {'query_id': None, 'state': 'done', 'reason': s.reason,
                    'iterations': s.iteration, 'stamp': round(time.time(), 3),
                    'instance': self.instance}
            self.summary_pub.publish(String(data=yaml.safe_dump(done, sort_keys=False)))
            for pub in (self.path_a_pub, self.path_b_pub):    # no query is shown any more
                pub.publish(empty_path(self.get_clock().now().to_msg(), self.frame_id))
            self.get_logger().info(f'done after {s.iteration} answers: {s.reason}')
        if s.iteration > 0:
            self.weights_pub.publish(matrix_to_msg(s.learner.estimate(), self.names,
                                                   f'estimate {s.iteration}'))
        if self.nav is not None:
            q = s.current
            paths = None if q is None else query_paths(self.bank, s.learner, q)
            self.nav.on_session(self.weights, self.bank, s.learner, s.iteration + 1,
                                s.learner.estimate(), paths)
        self._status()

    @guarded('answer')
    @trusted('query/answer', 'trusted_answer_sources', 'answer')
    def on_answer(self, msg: String, info: dict) -> None:
        # latency clock starts when the middleware received the answer (system time, ns)
        t0 = int(info.get('received_timestamp') or 0) or time.time_ns()
        source = f"{self.answer_sub.topic_name} seq {info.get('publication_sequence_number')}"
        try:
            qid, choice = parse_answer(msg.data)
        except ValueError as exc:
            self._reject('answer', str(exc))
            return
        self.take_answer(qid, choice, source, t0, msg.data, self.topic_hint())


def main(args: Optional[list[str]] = None) -> None:
    run_node(LearnerNode, args)


if __name__ == '__main__':
    main()
