"""
User-proxy node: answers queries as a simulated user or for a person at a terminal.

* ``mode: simulated``: hidden true weights (parameter ``true_weights``, or drawn from
  ``run_streams(seed, run).user`` like ``experiment.run_once``) and a core choice model; each
  answer is derived from (seed, run, query id, both paths' features) by
  ``core.derived_answers``, not from a stream position, so either node can restart at any
  moment and a ROS session equals ``run_once(..., derived=True)`` answer for answer.
* ``mode: operator``: prints each query once, with both paths drawn side by side on the grid,
  and reads ``A`` / ``B`` / ``same`` / ``undo`` from the keyboard, saying what the learner did
  with each answer and when the learner is gone (``nodes/operator_mode.py``). Only this mode
  reads stdin.

Both modes act only on the query the learner's latched ``query/summary`` currently names, and
the simulated user answers only when ``query/features`` of that id agree with the summary: a
features message for another id (a forged "future" query) is kept aside and never answered.
"""

from __future__ import annotations

import sys
import threading
from typing import Any, Optional, TextIO

from msg_adapters import (msg_to_matrix, parse_status, parse_summary, query_id_of,
                          status_line, summary_agrees)
from msg_adapters.answers import WORD_OF_CHOICE
from nav_msgs.msg import Path as PathMsg
import numpy as np
from pref_learning_ros.core.derived_answers import derived_choice
from pref_learning_ros.core.model import check_weights
from pref_learning_ros.core.users import make_choice_model, SimulatedUser
from pref_learning_ros.experiments.simulation import run_streams
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray, String

from .common import (choice_param, declare_scenario_streams, describe, guarded, GuardedNode,
                     LATCHED, run_node, trusted, VOLATILE)
from .guard import StatusPacer
from .operator_mode import OperatorMode
from .replay import LatchedInputs, QUIET_S
from .session_end import EndCheck

MODES = ('simulated', 'operator')
USER_MODELS = ('logistic', 'pstep', 'deterministic')
KEEP_FEATURES = 4          # features messages kept (the current query's and the newest others)


class UserProxyNode(OperatorMode, GuardedNode):
    """Subscribes to the query, publishes ``<id>:A`` or ``<id>:B`` on ``query/answer``."""

    def __init__(self, input_stream: Optional[TextIO] = None,
                 output_stream: Optional[TextIO] = None, **kwargs: Any) -> None:
        super().__init__('user_proxy', **kwargs)
        dp = self.declare_parameter
        self.mode = choice_param(self, 'mode', 'simulated', MODES, 'who answers')
        self.scenario, self.seed, self.run = declare_scenario_streams(
            self, 'bundled scenario name or scenario file (features, weight space)',
            'run index of the random streams')
        scen = self.scenario
        w_param = dp('true_weights', Parameter.Type.DOUBLE_ARRAY, describe(
            'hidden true weights (simulated); unset: drawn from run_streams(seed, run).user',
            read_only=True)).value
        model = choice_param(self, 'user_model', 'logistic', USER_MODELS,
                             'simulated choice model')
        temperature = dp('temperature', 1.0, describe(
            'logistic temperature T: P(A) = sigmoid((u_a - u_b) / T)', lo=1e-9, hi=1e12,
            read_only=True)).value
        p = dp('p', scen.p, describe('pstep: probability of picking the better path',
                                     lo=0.0, hi=1.0, read_only=True)).value
        self.answer_delay = dp('answer_delay', 0.0, describe(
            'simulated: seconds of "thinking" before each answer is published', lo=0.0,
            hi=3600.0, read_only=True)).value
        indifference = dp('indifference', 0.0, describe(
            'simulated: δ, answer "about the same" when the utilities differ by less (and the '
            'learner takes it; 0: never; the study used 5 on mobile-s, 0.1 on driver)',
            lo=0.0, hi=1e12, read_only=True)).value
        self.names = scen.feature_names
        self.out = output_stream if output_stream is not None else sys.stdout
        self.answered: set[int] = set()
        self._answered_keys: set[tuple] = set()     # simulated: (query id, summary stamp)
        self.rejected = 0
        self.user: Optional[SimulatedUser] = None
        st = run_streams(self.seed, self.run)
        if self.mode == 'simulated':
            if w_param is not None and len(w_param) > 0:
                w_u = check_weights(list(w_param), scen.dim, name='true_weights')
            else:
                w_u = scen.weight_space.sample(st.user, 1)[0]
            self.user = SimulatedUser(w_u, scen.sense,
                                      make_choice_model(model, temperature, p), st.answers,
                                      indifference)

        self.answer_pub = self.create_publisher(String, 'query/answer', VOLATILE)
        self.status_pub = self.create_publisher(String, '~/status', LATCHED)
        self._pacer = StatusPacer(self, self._status_rejected, self.get_logger().warning)
        self.map_topic = dp('map_topic', '', describe(
            "OccupancyGrid to draw the paths on; '': every '*/map' grid on the graph (a "
            'renamed planner keeps its drawing)', read_only=True)).value
        self._features: dict[int, np.ndarray] = {}
        self._pending: Optional[int] = None
        self._shown: set[tuple] = set()     # operator: (query id, stamp) printed
        self._lock = threading.Lock()
        self._summary: Optional[dict] = None
        self._summary_text = ''
        self._paths: dict[str, Optional[PathMsg]] = {'a': None, 'b': None}
        self._grid: Optional[tuple[np.ndarray, Any]] = None
        self._map_subs: dict[str, Any] = {}
        self._reader: Optional[threading.Thread] = None
        self.latched = LatchedInputs(self, [
            (Float64MultiArray, 'query/features', self.on_features, LATCHED),
            (String, 'query/summary', self.on_summary, LATCHED)])
        self.create_timer(QUIET_S, self._after_flood)
        self.end = EndCheck()                       # a done counts once the status says so
        if self.mode != 'operator':                 # the operator follows status already
            self.create_subscription(String, 'query/status', self.on_learner_status, LATCHED)
        if self.mode == 'operator':
            self._start_operator(input_stream)
        self._status(event='ready', mode=self.mode)

    # -- common -------------------------------------------------------------------------------
    def _status(self, **fields: Any) -> None:
        doc = {'mode': self.mode, 'answered': len(self.answered), 'rejected': self.rejected,
               **fields}
        self.status_pub.publish(status_line(doc))

    def _reject(self, what: str, reason: str) -> None:
        self.rejected += 1
        self.latched.junk()
        self._rejection = (what, reason)
        self._pacer.request(f'rejected {what}: {reason}')   # a burst: one status per 0.1 s

    def _status_rejected(self) -> None:
        what, reason = self._rejection
        self._status(event='rejected', input=what, reason=reason)

    @guarded('flood recovery')
    def _after_flood(self) -> None:
        """Replay the latched inputs when junk came and stopped and the open query waits."""
        doc = self._summary
        if self.user is None or not self.latched.due():
            return
        if doc is not None and (doc.get('query_id') is None or (
                doc['query_id'], doc.get('stamp')) in self._answered_keys):
            return                               # finished, or answered: nothing was lost
        self.get_logger().info('inputs were rejected and the open query is unanswered: '
                               'subscribing again to replay the latched query')
        self.latched.replay()

    def _answer(self, qid: int, word: str) -> None:
        text = f'{qid}:{word}'
        self.answered.add(qid)
        self.answer_pub.publish(String(data=text))
        self._status(event='answered', answer=text)

    @property
    def current_id(self) -> Optional[int]:
        """Return the query id the latest (valid) summary names, or None."""
        doc = self._summary
        return None if doc is None else doc.get('query_id')

    @guarded('query/features')
    @trusted('query/features', 'trusted_learners', 'query/features')
    def on_features(self, msg: Float64MultiArray) -> None:
        """Keep a query's features; answer (simulated) once the summary names that query."""
        try:
            tag, _, f = msg_to_matrix(msg, self.names)
            qid = query_id_of(tag)
            if f.shape[0] != 2:
                raise ValueError(f'expected 2 rows (A, B), got {f.shape[0]}')
        except ValueError as exc:
            self._reject('query/features', str(exc))
            return
        if self.user is None and qid in self.answered:
            return                               # operator: a query already answered
        self._features.pop(qid, None)
        self._features[qid] = f                  # newest last
        others = [k for k in self._features if k != self.current_id]
        for old in others[:max(0, len(self._features) - KEEP_FEATURES)]:
            del self._features[old]              # a flood never evicts the current query
        self._maybe_answer()

    def _maybe_answer(self) -> None:
        """
        Answer (simulated user) the summary's query once its features agree with the summary.

        The answer is derived from (seed, run, query id, both paths' features), so it is the same
        whenever it is asked. Each publication of the summary is answered once (keyed by its
        stamp): a restarted learner that publishes its open query again gets the same answer
        again, and the learner refuses a duplicate of an answer it already has.
        """
        qid = self.current_id
        if self.user is None or qid is None:
            return
        key = (qid, self._summary.get('stamp'))
        f = self._features.get(qid)
        if key in self._answered_keys or f is None:
            return
        if not summary_agrees(self._summary, self.names, f):
            del self._features[qid]
            self._reject(f'query/features {qid}', 'the features disagree with the summary')
            return
        choice = derived_choice(self.user, self.seed, self.run, qid, f[0], f[1],
                                bool(self._summary.get('equal_answers')))
        self._answered_keys.add(key)
        word = WORD_OF_CHOICE[choice]
        if self.answer_delay <= 0:
            self._answer(qid, word)
        else:
            self._delayed(qid, word)

    def _delayed(self, qid: int, word: str) -> None:
        timer = None

        def fire() -> None:
            timer.cancel()
            self.destroy_timer(timer)
            self._answer(qid, word)

        timer = self.create_timer(self.answer_delay, fire)

    @guarded('query/summary')
    @trusted('query/summary', 'trusted_learners', 'query/summary')
    def on_summary(self, msg: String) -> None:
        """Take the summary as the one current query (or the end of the session)."""
        try:
            doc = parse_summary(msg)
        except ValueError as exc:
            self._reject('query/summary', str(exc))
            return
        if doc.get('query_id') is None and not self.end.on_done(doc, msg.data):
            self.get_logger().info('a "done" summary: the session ends once the learner\'s '
                                   'status says done too')
            return
        if doc.get('query_id') is not None:
            self.end.on_query()
        self._take_summary(doc, msg.data)

    def _take_summary(self, doc: dict, text: str) -> None:
        self._summary, self._summary_text = doc, text
        if self.user is not None:
            self._maybe_answer()
            return
        self._operator_summary(doc)

    @guarded('query/status')
    @trusted('query/status', 'trusted_learners', 'query/status')
    def on_learner_status(self, msg: String) -> None:
        """Follow the learner's status in simulated mode, for ``_end_status``."""
        try:
            doc = parse_status(msg)
        except ValueError as exc:
            self._reject('query/status', str(exc).splitlines()[0])
            return
        self._end_status(doc)

    def _end_status(self, doc: dict) -> None:
        """Let a status confirm a held done summary, or show it forged (``session_end``)."""
        held = self.end.held
        verdict = self.end.on_status(doc)
        if verdict == 'confirmed':
            self.end.held = None
            self._take_summary(*held)
        elif verdict == 'forged':
            self._reject('query/summary', 'a "done" summary the learner\'s status contradicts '
                         f"(it asks query {doc.get('query_id')}): ignored")


def main(args: Optional[list[str]] = None) -> None:
    run_node(UserProxyNode, args)


if __name__ == '__main__':
    main()
