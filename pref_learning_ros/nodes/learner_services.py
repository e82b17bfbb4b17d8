"""
The learner's typed interfaces: services, the typed query topic, the planner as a service.

``~/answer``, ``~/undo``, ``~/status``, ``query/typed``, ``planner_services`` here; the
``LearnPreference`` action ``~/learn`` in ``learner_action``.

Everything here sits beside the std_msgs topics, which stay the design's contract: an answer
through ``~/answer`` or ``~/undo`` goes through the same ``LearnerNode.take_answer`` as a
``query/answer`` text, is journaled the same way and shows on ``query/status`` the same way, and
the reply carries the outcome. ``planner_services`` names planners that serve
``pref_learning_interfaces/srv/ComputePaths``; the learner calls each of them for every request
it also publishes on ``planner/request``, the first reply (topic or service) wins, and an
unanswered request is sent again after ``request_timeout`` as on the topic. Without the built
``pref_learning_interfaces`` package the node logs one line and runs on the topics alone.
"""

from __future__ import annotations

import time
from typing import Any, Optional

from msg_adapters import typed
from msg_adapters.planning import PlanReply

from .common import describe, LATCHED
from .learner_support import status_doc


class LearnerInterfaces:
    """The typed services, the typed query topic and the service planners of one learner."""

    def __init__(self, node: Any) -> None:
        from pref_learning_interfaces.msg import Query
        from pref_learning_interfaces.srv import Answer, ComputePaths, GetStatus, Undo
        from .learner_action import LearnAction
        self.node = node
        self.ComputePaths = ComputePaths
        self.query_pub = node.create_publisher(Query, 'query/typed', LATCHED)
        self._query: Any = None
        self._query_timer: Any = None
        self.services = [node.create_service(Answer, '~/answer', self.on_answer),
                         node.create_service(Undo, '~/undo', self.on_undo),
                         node.create_service(GetStatus, '~/status', self.on_status)]
        names = node.declare_parameter('planner_services', [''], describe(
            'ComputePaths services to ask for Ω besides planner/request (e.g. '
            '/planner/compute_paths); the first reply wins', read_only=True)).value
        self.clients = [node.create_client(ComputePaths, n) for n in names if n]
        self.pending: dict[str, list] = {}     # request id -> (client, future) of the calls
        self.action = LearnAction(node)

    # -- answers ------------------------------------------------------------------------------
    def on_answer(self, request: Any, response: Any) -> Any:
        """``~/answer``: the choice word to the core's, then ``take_answer``; outcome back."""
        t0 = time.time_ns()
        node = self.node
        try:
            choice = typed.choice_of(request.choice)
        except ValueError as exc:
            node._reject(f'~/answer to query {request.query_id}', str(exc))
            return _fill(response, False, str(exc), node.open_query_id())
        out = node.take_answer(int(request.query_id), choice, 'service ~/answer', t0)
        return _fill(response, *out)

    def on_undo(self, request: Any, response: Any) -> Any:
        """``~/undo``: take back the answer to ``query_id`` (it must be the last one)."""
        out = self.node.take_answer(int(request.query_id), None, 'service ~/undo')
        return _fill(response, *out)

    def on_status(self, request: Any, response: Any) -> Any:
        """``~/status``: the ``query/status`` document as a typed ``LearnerStatus``."""
        response.status = self.status()
        return response

    def status(self) -> Any:
        """Return the learner's state as ``LearnerStatus``."""
        node, s = self.node, self.node.session
        est = s.learner.estimate() if s is not None and s.iteration > 0 else None
        return typed.status_msg(status_doc(node), node.names, est,
                                s.stop_threshold if s is not None else node.stop_threshold)

    def on_query(self, pa: Any, pb: Any, query_id: int, stamp: Any) -> None:
        """
        Publish the query just asked on ``query/typed`` (beside the std_msgs topics).

        Deferred to the executor's next turn (a one-shot timer): building the typed paths is
        kept off the answer's reply and the std_msgs query topics, which go out first.
        """
        node = self.node
        self._query = (query_id, node.session.iteration, node.session.max_iterations, pa, pb,
                       stamp)
        if self._query_timer is None:
            self._query_timer = node.create_timer(0.0, self._publish_query)

    def _publish_query(self) -> None:
        node, timer = self.node, self._query_timer
        self._query_timer = None
        node.destroy_timer(timer)
        qid, iteration, budget, pa, pb, stamp = self._query
        equal = status_doc(node).get('equal_answers', True)
        self.query_pub.publish(typed.query_msg(qid, iteration, budget, node.names, pa, pb,
                                               stamp, node.frame_id, bool(equal)))

    # -- the planner as a service -------------------------------------------------------------
    def planners_present(self) -> bool:
        """Return whether any ``planner_services`` server is up."""
        return any(c.service_is_ready() for c in self.clients)

    def request(self, rid: str, weights: Any) -> None:
        """Call every ready planner service for request ``rid`` (a resend drops the old calls)."""
        for client, future in self.pending.pop(rid, []):
            if not future.done():
                client.remove_pending_request(future)
        req = self.ComputePaths.Request(request=typed.plan_request(rid, weights,
                                                                   self.node.names))
        calls = []
        for client in self.clients:
            if client.service_is_ready():
                future = client.call_async(req)
                future.add_done_callback(lambda f, r=rid, c=client: self._on_reply(r, c, f))
                calls.append((client, future))
        self.pending[rid] = calls

    def _on_reply(self, rid: str, client: Any, future: Any) -> None:
        node = self.node
        if future.cancelled() or rid not in node.requests:
            return
        self.pending[rid] = [cf for cf in self.pending.get(rid, []) if cf[1] is not future]
        try:
            msg = future.result().reply
            rows = node.requests[rid]
            name = msg.planner or client.srv_name
            if msg.error:
                reply = PlanReply(rid, name, (), error=msg.error)
            else:
                reply = PlanReply(rid, name, tuple(typed.reply_paths(
                    msg, node.names, rows.stop - rows.start)))
            if msg.request_id != rid:
                raise ValueError(f'reply names request {msg.request_id!r}, not {rid!r}')
        except Exception as exc:  # noqa: B902 - a bad reply is a rejected input, not a crash
            node._reject(f'{client.srv_name} reply', str(exc))
            return
        node.take_reply(reply)


def _fill(response: Any, accepted: bool, reason: str, next_query_id: Optional[int]) -> Any:
    response.accepted, response.reason = bool(accepted), str(reason)
    response.has_next = next_query_id is not None
    response.next_query_id = int(next_query_id or 0)
    return response


def add_interfaces(node: Any) -> Optional[LearnerInterfaces]:
    """Return the node's typed interfaces, or None (one log line) without the package."""
    if not typed.available():
        node.get_logger().warning(typed.MISSING)
        return None
    return LearnerInterfaces(node)
