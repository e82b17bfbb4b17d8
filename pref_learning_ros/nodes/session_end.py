"""
Whether a "done" summary really ends the session: the learner's own status must say so too.

Anyone on the domain can publish ``{query_id: null, state: done}`` on ``query/summary``. The
user proxy therefore takes a done only once the learner's ``query/status`` (latched, and sent
again every heartbeat) says ``state: done`` as well, from the same learner ``instance`` when the
done names one. A status that still asks a query after the done arrived (and is newer than it,
when the done carries a ``stamp``) shows the done was forged: it is refused, and the query that
was open stays open all along. With ``trusted_learners`` set, both topics are checked against
the list besides.
"""

from __future__ import annotations

from typing import Any, Optional


def _number(value: Any) -> Optional[float]:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    return float(value) if ok else None


class EndCheck:
    """A done summary held until the learner's status confirms it (or shows it forged)."""

    def __init__(self) -> None:
        self.status: Optional[dict[str, Any]] = None     # the learner's latest status
        self.held: Optional[tuple[dict, str]] = None     # a done summary not yet confirmed

    def _same_learner(self, status: dict, done: dict) -> bool:
        a, b = status.get('instance'), done.get('instance')
        return a is None or b is None or a == b

    def confirms(self, status: Optional[dict], done: dict) -> bool:
        """Return whether ``status`` says the learner of ``done`` has finished."""
        return status is not None and status.get('state') == 'done' \
            and status.get('query_id') is None and self._same_learner(status, done)

    def on_done(self, doc: dict, text: str) -> bool:
        """Take a done summary: True to end now (the status already says done), else held."""
        if self.confirms(self.status, doc):
            self.held = None
            return True
        self.held = (doc, text)
        return False

    def on_query(self) -> None:
        """Forget a held done: a summary that names a query came after it."""
        self.held = None

    def on_status(self, status: dict) -> Optional[str]:
        """Take a status: 'confirmed' ends the held done, 'forged' refuses it, None: neither."""
        self.status = status
        if self.held is None:
            return None
        done = self.held[0]
        if self.confirms(status, done):
            return 'confirmed'
        t_done, t_status = _number(done.get('stamp')), _number(status.get('stamp'))
        newer = t_done is None or (t_status is not None and t_status > t_done)
        if status.get('query_id') is not None and newer:
            self.held = None
            return 'forged'
        return None
