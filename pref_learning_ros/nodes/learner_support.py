"""
ROS-free helpers of the learner node: paced planner requests, liveness, the status document.

Kept apart from ``learner_node`` so each is a small pure piece with its own tests
(``test/test_learner_support.py``) and the node stays a thin layer of callbacks.
"""

from __future__ import annotations

import time
from typing import Any, Optional

import numpy as np
from pref_learning_ros.core.stopping import promise

from .learner_journal import journal_status

EQUAL_ANSWERS = True               # every learner takes choice 2, "about the same" (learners.md)
LETTERS = 'AB='                    # status letter of choice 0 (A), 1 (B), 2 (about the same)


class RequestPlan:
    """
    The planner requests that build Ω: ids, rows, a window of requests in flight, replies.

    At most ``window`` requests are outstanding at once (below the planner's queue depth, so a
    burst never overflows it and waits for ``timeout``); each reply frees a slot for the next
    request, so a healthy planner builds Ω at its own pace at any ``request_block``. A request
    unanswered for ``timeout`` seconds is sent again; replies already received are kept, so a
    planner that comes back resumes the build where it stopped.
    """

    def __init__(self, token: str, n: int, block: int, window: int, timeout: float) -> None:
        if n < 1 or block < 1 or window < 1 or not timeout > 0:
            raise ValueError('need n, block, window >= 1 and timeout > 0')
        self.rows = {f'{token}.{k}': slice(lo, min(lo + block, n))
                     for k, lo in enumerate(range(0, n, block))}
        self.window = int(window)
        self.timeout = float(timeout)
        self.sent: dict[str, float] = {}
        self.replied: set[str] = set()
        self.last_progress: Optional[float] = None    # time of the last reply

    @property
    def complete(self) -> bool:
        return len(self.replied) == len(self.rows)

    def outstanding(self, now: float) -> int:
        """Count the requests sent, not answered, and not yet timed out."""
        return sum(1 for rid, t in self.sent.items()
                   if rid not in self.replied and now - t < self.timeout)

    def due(self, now: float) -> list[str]:
        """Return the ids to send now (timed-out ones first, then new ones) and mark them sent."""
        free = self.window - self.outstanding(now)
        out: list[str] = []
        for rid in self.rows:
            if free <= len(out):
                break
            if rid in self.replied:
                continue
            t = self.sent.get(rid)
            if t is None or now - t >= self.timeout:
                out.append(rid)
        for rid in out:
            self.sent[rid] = now
        return out

    def reply(self, rid: str, now: float) -> None:
        self.replied.add(rid)
        self.last_progress = now


def replay_history(session: Any, answers: list, texts: list[str]) -> list:
    """
    Submit every parsed ``history`` answer to a fresh ``session``; return the applied answers.

    A history that parses but does not replay (a stale or repeated id, an answer after the
    session ended) raises ``ValueError`` naming the entry, so the node refuses the whole
    history rather than run on part of it.
    """
    applied = []
    for k, a in enumerate(answers):
        try:
            applied.append(session.submit(*a))
        except ValueError as exc:
            raise ValueError(f'history entry {k + 1} of {len(answers)} ({texts[k]!r}) does '
                             f'not replay: {exc}; the session is not started') from None
    return applied


def waiting_reason(now: float, *, building: bool, asking: bool, has_planner: bool,
                   since: float, planner_timeout: float, answer_timeout: float,
                   query_opened: Optional[float]) -> Optional[str]:
    """
    Return why the session is stuck (``no planner``, ``no answer for 120 s``), or ``None``.

    ``since`` is when the build started or last made progress; a timeout of 0 disables its
    check. The reason is status text for a person, so it names the missing party.
    """
    if building and planner_timeout > 0 and now - since >= planner_timeout:
        return 'no planner' if not has_planner else f'no planner reply for {planner_timeout:g} s'
    if asking and answer_timeout > 0 and query_opened is not None \
            and now - query_opened >= answer_timeout:
        return f'no answer for {answer_timeout:g} s'
    return None


def status_doc(node: Any) -> dict[str, Any]:
    """Return the learner node's status document (published as YAML on ``query/status``)."""
    s = node.session
    doc: dict[str, Any] = {'state': node.state, 'iteration': s.iteration if s else 0,
                           'max_iterations': node.max_iterations}
    if node.failed or node.waiting:
        doc['reason'] = node.failed or node.waiting
    if node.build_s is not None:
        doc['build_s'] = round(node.build_s, 3)
    if s is None:
        doc['bank'] = f'{len(node.replies)}/{len(node.requests)} planner replies'
    else:
        doc['query_id'] = s.current.id if s.current else None
        doc['open_regret'] = float(s.open_regret)
        said = promise(s.learner, s.stop_threshold)       # the stop's promise, in words
        if said:
            doc['stop_promise'] = said
        doc['answers'] = ''.join(LETTERS[a.choice] for a in s.learner.history)
        if s.done:
            doc['reason'] = s.reason
    if node._t_query is not None and s is not None and not s.done:
        doc['query_age_s'] = round(time.monotonic() - node._t_query, 3)
    doc.update({'ack': node.ack, 'accepted': node.accepted, 'rejected': node.rejected,
                'dropped': node.dropped, 'heartbeat': node.heartbeat,
                'stamp': round(time.time(), 3), 'instance': node.instance})
    doc.update(journal_status(node))
    doc['equal_answers'] = EQUAL_ANSWERS
    if node.latencies_ms:
        doc['answer_to_query_ms'] = round(node.latencies_ms[-1], 3)
        if s is not None and s.done:
            doc['answer_to_query_ms_median'] = round(float(np.median(node.latencies_ms)), 3)
    _pair_status(doc, getattr(node, 'nav', None), node.latencies_ms)
    doc['last'] = node._last
    return doc


def _pair_status(doc: dict[str, Any], nav: Any, latencies_ms: list) -> None:
    """
    Describe the one session on a robot-given pair: the session's fields follow the pair.

    Once a goal has opened a pair, ``iteration`` and ``answers`` count every answer of the
    session (all pairs), ``query_id`` and ``open_regret`` are the active pair's, and the state
    is ``done`` (with the reason) when nothing more is asked, as for the plain session.
    """
    if nav is None:
        return
    if nav.pending is not None and doc['state'] != 'failed':
        doc['state'], doc['reason'] = 'waiting', nav.pending
    c = nav.contexts
    if c is not None:
        letters = ''.join(LETTERS[a.choice] for a in c.answers)
        doc.update(iteration=len(c.answers), answers=letters, open_regret=c.open_regret,
                   query_id=c.current.id if c.current else None, pair=c.active,
                   pair_query_id=c.current.id if c.current else None, pair_answers=letters)
        if c.current is None and doc['state'] in ('asking', 'done'):
            doc['state'], doc['reason'] = 'done', c.reason
            doc.pop('query_age_s', None)
            if latencies_ms:
                doc['answer_to_query_ms_median'] = round(float(np.median(latencies_ms)), 3)
        elif doc['state'] == 'done':             # the file pair's session ended, this pair asks
            doc['state'] = 'asking'
            doc.pop('reason', None)
