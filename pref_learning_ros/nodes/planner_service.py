"""
The planner as a service: ``~/compute_paths`` (``pref_learning_interfaces/srv/ComputePaths``).

Weights in (``PlanRequest``: request id, feature names, rows of weights), one optimal path and
its features per row out (``PlanReply``, with the planner's name and an ``error`` that says why
nothing was planned). A robot's own planner, in any language, serves the learner by implementing
this one service; the learner names it in ``planner_services``. The ``planner/request`` /
``planner/reply`` topics stay: the service sits beside them, with the same checks and limits.
"""

from __future__ import annotations

from typing import Any, Optional

from msg_adapters import typed


class PlannerService:
    """``~/compute_paths`` of a ``PlannerNode``."""

    def __init__(self, node: Any) -> None:
        from pref_learning_interfaces.srv import ComputePaths
        self.node = node
        self.service = node.create_service(ComputePaths, '~/compute_paths', self.on_request)

    def on_request(self, request: Any, response: Any) -> Any:
        """Plan every weight row; a request that does not fit gets an error reply."""
        node, req = self.node, request.request
        rid = req.request_id
        try:
            w = typed.request_weights(req, node.names)
            if w.shape[0] > node.max_request_rows:
                raise ValueError(f'{w.shape[0]} rows is above max_request_rows '
                                 f'{node.max_request_rows}')
            paths = node.planner.optimal_paths(w)
        except ValueError as exc:
            node._reject(f'~/compute_paths {rid or "(no id)"}', str(exc))
            response.reply = typed.plan_reply(rid, node.planner_name, node.names,
                                              error=str(exc))
            return response
        response.reply = typed.plan_reply(rid, node.planner_name, node.names, paths,
                                          node.get_clock().now().to_msg(), node.frame_id)
        node.served += 1
        node._status(event='served', request=rid, paths=len(paths), via='~/compute_paths')
        return response


def add_planner_service(node: Any) -> Optional[PlannerService]:
    """Return the node's ``~/compute_paths``, or None (one log line) without the package."""
    if not typed.available():
        node.get_logger().warning(typed.MISSING)
        return None
    return PlannerService(node)
