"""
Console node: the operator's console in a browser, answering the learner's queries.

Serves one page (``display/web``) on ``http://localhost:<port>/`` and keeps it up to date from
the learner's latched topics (``query/summary``, ``query/path_a``, ``query/path_b``,
``query/status``), the planner's ``plan`` (the learned path) and map. The page's answers come
back checked (``display.console_server.check_answer``) and go out id-qualified on
``query/answer`` (``<id> A``, ``<id> B``, ``<id> same``, ``<id> undo``); each request returns
once the learner's status acknowledges or refuses it. The page shows within a second when the
learner is gone (``nodes/liveness.py``) and answers are refused until it is back. Beyond
localhost the ``host`` needs ``allow_remote: true`` and a token in the URL (``token``, or a
random one).
"""

from __future__ import annotations

import secrets
from typing import Any, Callable, Optional

from msg_adapters import msg_to_grid, msg_to_poses, parse_status, parse_summary, stamp_to_sec
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
from pref_learning_ros.display.answer_ack import (check_learner, GONE, REFUSED, sent, TAKEN,
                                                  wait_outcome)
from pref_learning_ros.display.console_server import (AnswerRefused, ConsoleServer,
                                                      ConsoleState, LOCAL_HOSTS)
from pref_learning_ros.display.console_view import ConsoleView
from pref_learning_ros.environments import load_scenario
from std_msgs.msg import Float64MultiArray, String

from .common import describe, GuardedNode, LATCHED, run_node, VOLATILE
from .guard import one_line
from .liveness import LearnerWatch


class ConsoleNode(GuardedNode):
    """Topics in, page state out; page answers in, ``query/answer`` out."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('console', **kwargs)
        dp = self.declare_parameter
        name = dp('scenario', 'mobile-s', describe(
            'bundled scenario name or scenario file (zones, start, goal, feature names)',
            read_only=True)).value
        self.scenario = load_scenario(name)
        pair = dp('start_goal_pair', 0, describe("start-goal pair drawn (as the planner's)",
                                                 lo=0, hi=1023, integer=True,
                                                 read_only=True)).value
        n_pairs = len(self.scenario.start_goal_pairs)
        if pair >= n_pairs:
            raise ValueError(f'start_goal_pair {pair} does not exist in {self.scenario.name} '
                             f'(it has {n_pairs}: 0..{n_pairs - 1})')
        host = dp('host', '127.0.0.1', describe('address to serve on', read_only=True)).value
        port = dp('port', 8080, describe('TCP port (0: any free port)', lo=0, hi=65535,
                                         integer=True, read_only=True)).value
        allow_remote = dp('allow_remote', False, describe(
            'must be true to serve beyond localhost', read_only=True)).value
        token = dp('token', '', describe(
            "token the URL must carry ('' : none on localhost, random beyond)",
            read_only=True)).value
        if host not in LOCAL_HOSTS and not allow_remote:
            raise ValueError(f'host {host!r} is beyond localhost: set allow_remote: true '
                             '(the page then needs a token in its URL)')
        if host not in LOCAL_HOSTS and not token:
            token = secrets.token_urlsafe(16)
        self.state = ConsoleState()
        self.view = ConsoleView(self.state, self.scenario, int(pair))
        self.sent: list[str] = []
        self.rejected = 0
        self.answer_pub = self.create_publisher(String, 'query/answer', VOLATILE)
        self._listen(String, 'query/summary', lambda m: self.view.on_summary(parse_summary(m)))
        self._listen(String, 'query/status', self._on_status)
        self.watch = LearnerWatch(self, self.view.on_learner)
        for which in ('A', 'B'):
            self._listen(PathMsg, f'query/path_{which.lower()}',
                         lambda m, w=which: self.view.on_path(
                             w, *msg_to_poses(m), stamp_to_sec(m.header.stamp)))
        self._listen(PathMsg, 'plan', lambda m: self.view.on_plan(*msg_to_poses(m)))
        self._listen(Float64MultiArray, 'plan/features', lambda m: self.view.on_plan_label(
            m.layout.dim[0].label if m.layout.dim else ''))
        self._listen(OccupancyGrid, 'planner/map', self._on_map)
        self.server = ConsoleServer(self.state, self._submit, host, int(port), token).start()
        self.url = self.server.url
        self.get_logger().info(f'operator console on {self.url}')

    def _listen(self, kind: type, topic: str, take: Callable[[Any], None]) -> None:
        def callback(msg: Any) -> None:
            try:
                take(msg)
            except Exception as exc:  # noqa: B902 - no message may end the console
                self.rejected += 1
                self.get_logger().warning(f'rejected {topic}: {one_line(exc)}')
        self.create_subscription(kind, topic, callback, LATCHED)

    def _on_map(self, msg: OccupancyGrid) -> None:
        cells, info = msg_to_grid(msg)
        self.view.on_grid(cells, info.resolution, (info.origin_x, info.origin_y))

    def _on_status(self, msg: String) -> None:
        self.view.on_status(parse_status(msg))
        self.watch.heard()

    def _submit(self, text: str) -> str:
        """
        Publish a checked answer and wait for the learner to take it (HTTP server's thread).

        Returns what the learner said; raises ``AnswerRefused`` when it refused the answer
        (409), went away before taking it (503) or did not acknowledge it in time (504).
        """
        check_learner(self.state)                # the learner gone: 503, nothing sent
        pending = sent(text, self.state.snapshot()[1].get('status') or {})
        self.sent.append(text)
        self.answer_pub.publish(String(data=text))
        kind, message = wait_outcome(self.state, pending)
        if kind != TAKEN:
            self.get_logger().warning(f'answer {text!r}: {message}')
            raise AnswerRefused(message, {REFUSED: 409, GONE: 503}.get(kind, 504))
        return message

    def destroy_node(self) -> None:
        self.server.stop()
        super().destroy_node()


def main(args: Optional[list[str]] = None) -> None:
    run_node(ConsoleNode, args)


if __name__ == '__main__':
    main()
