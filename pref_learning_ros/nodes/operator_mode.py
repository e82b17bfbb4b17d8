"""
The terminal operator of ``user_proxy_node`` (``mode: operator``): a person answers by typing.

Each query is printed once, as soon as its summary and both paths agree and the map has come
(or after ``MAP_WAIT_S`` without one): the same sentence as the browser console, both paths
drawn on the grid (or a Driver time strip). A query asked again (after an undo, or by a
restarted learner) is a new publication and is printed again. ``A``/``B``/``same`` answer
the open query, ``undo`` undoes the last answer and goes out as ``<id> undo`` with that answer's
id; every answer is confirmed with what the learner did with it (taken, refused, not
acknowledged). When the learner goes away (``nodes/liveness.py``) the terminal says so at once
and refuses answers until it is back.
"""

from __future__ import annotations

import threading
from typing import Optional, TextIO

from msg_adapters import msg_to_grid, msg_to_poses, parse_answer, parse_status, stamp_to_sec
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
from pref_learning_ros.display import wording
from pref_learning_ros.display.answer_ack import sent, TAKEN, wait_outcome
from pref_learning_ros.display.console_server import ConsoleState
from pref_learning_ros.display.scene import scene_of
from pref_learning_ros.display.terminal import driver_strip, side_by_side
from std_msgs.msg import String

from .common import guarded, LATCHED, report_fault, trusted
from .liveness import LearnerWatch

MAP_WAIT_S = 1.5            # a grid query waits this long for the map before it is printed


class OperatorMode:
    """The operator's half of ``UserProxyNode``: set up by ``_start_operator``."""

    def _start_operator(self, input_stream: Optional[TextIO]) -> None:
        import sys
        self._seen = ConsoleState()               # latest status + liveliness, for acks
        self._seen.update(status={}, learner={'alive': None, 'reason': ''})
        self._pending_key: Optional[tuple] = None
        self._waited: set = set()
        self.create_subscription(PathMsg, 'query/path_a', self.on_path_a, LATCHED)
        self.create_subscription(PathMsg, 'query/path_b', self.on_path_b, LATCHED)
        self.create_subscription(String, 'query/status', self.on_status, LATCHED)
        self.watch = LearnerWatch(self, self._on_learner)
        self._watch_maps()
        if not self.map_topic:
            self.create_timer(1.0, self._watch_maps)
        stream = input_stream if input_stream is not None else sys.stdin
        self._reader = threading.Thread(target=self._read_keys, args=(stream,), daemon=True)
        self._reader.start()

    def _say(self, text: str) -> None:
        print(text, file=self.out, flush=True)

    # -- the learner --------------------------------------------------------------------------
    def _on_learner(self, alive: Optional[bool], reason: str) -> None:
        was = self._seen.snapshot()[1]['learner'].get('alive')
        self._seen.update(learner={'alive': alive, 'reason': reason})
        if alive is False and was is not False:
            self._say(f'\n!!! {reason}: answers are not taken until it is back')
        elif alive and was is False:
            self._say('\nthe learner is back; its open query follows when it asks it')

    @guarded('query/status')
    @trusted('query/status', 'trusted_learners', 'query/status')
    def on_status(self, msg: String) -> None:
        """Keep the learner's latest status (acks, refusals, ``equal_answers``)."""
        try:
            doc = parse_status(msg)
        except ValueError as exc:
            self._reject('query/status', str(exc).splitlines()[0])
            return
        self._seen.update(status=doc)
        self.watch.heard()
        self._end_status(doc)                     # a done summary counts once status agrees

    def _operator_summary(self, doc: dict) -> None:
        """Take a summary: the query it names is pending unless this publication was answered."""
        qid = doc.get('query_id')
        if qid is None:
            self._say(f"\nsession finished: {doc.get('reason', '')}")
        with self._lock:
            key = (qid, doc.get('stamp'))
            self._pending = qid if qid is not None and key not in self._answered_keys else None
            self._pending_key = key
        self._show()

    # -- paths and map ------------------------------------------------------------------------
    @guarded('query/path_a')
    @trusted('query/path_a', 'trusted_learners', 'query/path_a')
    def on_path_a(self, msg: PathMsg) -> None:
        self._take_path('a', msg)

    @guarded('query/path_b')
    @trusted('query/path_b', 'trusted_learners', 'query/path_b')
    def on_path_b(self, msg: PathMsg) -> None:
        self._take_path('b', msg)

    def _take_path(self, which: str, msg: PathMsg) -> None:
        try:
            msg_to_poses(msg)
        except ValueError as exc:
            self._reject(f'query/path_{which}', str(exc))
            return
        self._paths[which] = msg
        self._show()

    def _watch_maps(self) -> None:
        """Subscribe to the map topic, or to every ``*/map`` OccupancyGrid not yet followed."""
        if self.map_topic:
            topics = [self.map_topic]
        else:
            topics = ['planner/map'] + [
                name for name, types in self.get_topic_names_and_types()
                if name.endswith('/map') and 'nav_msgs/msg/OccupancyGrid' in types]
        for topic in topics:
            full = self.resolve_topic_name(topic)
            if full not in self._map_subs:
                self._map_subs[full] = self.create_subscription(OccupancyGrid, full,
                                                                self.on_map, LATCHED)

    @guarded('planner/map')
    def on_map(self, msg: OccupancyGrid) -> None:
        try:
            self._grid = msg_to_grid(msg)
        except ValueError as exc:
            self._reject('planner/map', str(exc))
            return
        self._show()

    # -- printing -----------------------------------------------------------------------------
    def _complete(self) -> bool:
        """Return True when the pending query's summary and both paths agree."""
        qid, doc = self._pending, self._summary
        pa, pb = self._paths['a'], self._paths['b']
        if qid is None or doc is None or doc.get('query_id') != qid or pa is None or pb is None:
            return False
        return pa.header.stamp == pb.header.stamp and not (
            'stamp' in doc and abs(doc['stamp'] - stamp_to_sec(pa.header.stamp)) > 1e-6)

    def render(self, without_map: bool = False) -> Optional[str]:
        """Draw the pending query for the operator, once summary and both paths agree."""
        if not self._complete():
            return None
        qid, doc, pa, pb = self._pending, self._summary, self._paths['a'], self._paths['b']
        driver = self.scenario.environment == 'driver'
        if not driver and self._grid is None and not without_map:
            return None                          # wait for the map (``MAP_WAIT_S`` at most)
        text = [f'\n=== query {qid} ===', self._summary_text.rstrip(), self._wording(doc)]
        if driver:                               # a strip of positions
            scene = scene_of(self.scenario)
            text.append(driver_strip({'A': msg_to_poses(pa)[0], 'B': msg_to_poses(pb)[0],
                                      'o': np.asarray(scene['other']['poses'])},
                                     scene['lanes'], msg_to_poses(pa)[1]))
        elif self._grid is not None:
            cells, info = self._grid
            text.append(side_by_side(cells, info.resolution, (info.origin_x, info.origin_y),
                                     [msg_to_poses(pa)[0], msg_to_poses(pb)[0]],
                                     titles=('path A', 'path B')))
        else:
            text.append('(no map received yet: the paths are not drawn)')
        words = 'A, B or same' if self._takes_same(doc) is not False else 'A or B'
        text.append(f'Which path is better? Type {words} and Enter (query {qid}); '
                    f"'undo' takes back your last answer:")
        return '\n'.join(text)

    def _wording(self, doc: dict) -> str:
        """Word the differences as the browser console does (``display.wording``)."""
        names = self.names
        try:
            fa = wording.vector_of(names, doc.get('A', {}))
            fb = wording.vector_of(names, doc.get('B', {}))
        except ValueError as exc:
            return f'(differences not shown: {exc})'
        return wording.describe(names, fa, fb,
                                wording.feature_kinds(names, self.scenario.environment),
                                self.scenario.display_names())

    def _show(self, without_map: bool = False) -> None:
        key = self._pending_key
        if self.mode != 'operator' or self._pending is None or key in self._shown:
            return
        view = self.render(without_map)
        if view is not None:
            self._shown.add(key)
            self._say(view)
        elif self._complete() and key not in self._waited:
            self._waited.add(key)                # no map yet: print without it if none comes
            timer = None

            def fire() -> None:
                timer.cancel()
                self.destroy_timer(timer)
                if self._pending_key == key:
                    self._show(without_map=True)

            timer = self.create_timer(MAP_WAIT_S, fire)

    # -- the keyboard -------------------------------------------------------------------------
    def _read_keys(self, stream: TextIO) -> None:
        """Operator mode only: one answer per line from ``stream``."""
        for line in stream:
            if not line.strip():
                continue
            try:
                self._key(line)
            except ValueError as exc:
                self._say(str(exc))
            except Exception as exc:  # noqa: B902 - the keyboard thread must outlive bad input
                report_fault(self, 'keyboard', exc)
        self.get_logger().info('standard input closed; answer with ros2 topic pub on '
                               'query/answer instead')

    def _takes_same(self, doc: Optional[dict]) -> Optional[bool]:
        """Return whether the learner says it takes 'same' (None: it does not say)."""
        for d in (doc or {}, self._seen.snapshot()[1]['status']):
            if 'equal_answers' in d:
                return bool(d['equal_answers'])
        return None

    def _undo_id(self) -> Optional[int]:
        """Return the id of the last answered query (the summary's iteration), or None."""
        doc = self._summary or {}
        it = doc.get('iteration') if doc.get('query_id') is not None else doc.get('iterations')
        return it if isinstance(it, int) and not isinstance(it, bool) and it > 0 else None

    def _key(self, line: str) -> None:
        """Send one typed answer; raise ``ValueError`` (printed) when it cannot be sent."""
        answer = parse_answer(line)
        learner = self._seen.snapshot()[1]['learner']
        if learner.get('alive') is False:
            raise ValueError(f"not sent: {learner.get('reason')}; answer again when it is back")
        if answer.is_undo:
            last = self._undo_id()
            if last is None:
                raise ValueError('nothing to undo yet')
            if answer.query_id is not None and answer.query_id != last:
                raise ValueError(f'cannot undo query {answer.query_id}: only the last answer '
                                 f"can be undone (query {last}: type '{last} undo' or 'undo')")
            text = f'{last} undo'
        else:
            if answer.word == 'same' and self._takes_same(self._summary) is False:
                raise ValueError('this learner does not take "about the same": type A or B')
            with self._lock:
                pending = self._pending
                qid = pending if answer.query_id is None else answer.query_id
                if qid is None or qid != pending:
                    raise ValueError(f'no open query {qid}' if qid is not None
                                     else 'no open query yet')
                self._pending = None
                self._answered_keys.add(self._pending_key)
            text = f'{qid} {answer.word}'
        self._deliver(text)

    def _deliver(self, text: str) -> None:
        """Publish ``text`` and say what the learner did with it."""
        pending = sent(text, self._seen.snapshot()[1]['status'])
        qid = int(text.split()[0])
        if not text.endswith('undo'):
            self.answered.add(qid)
        self.answer_pub.publish(String(data=text))
        self._status(event='answered', answer=text)
        kind, message = wait_outcome(self._seen, pending)
        self._say(message if kind == TAKEN else f'!!! {message}')
        if kind != TAKEN:
            with self._lock:                 # the query is still open: it can be answered
                self._answered_keys.discard(self._pending_key)
                if self._summary and self._summary.get('query_id') == qid:
                    self._pending = qid
