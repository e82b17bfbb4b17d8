"""
Conversions to and from the typed messages of ``pref_learning_interfaces``.

Imported on its own (``from msg_adapters import typed``), never by ``msg_adapters/__init__``:
the typed interfaces are a built package (``./run setup`` builds it, ``colcon build`` on a ROS
machine), and everything else here works without it. ``available()`` says whether it is there;
``MISSING`` is the one line a node logs when it is not.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

from .answers import CHOICE_OF_WORD
from .paths import msg_to_path, path_to_msg

MISSING = ('pref_learning_interfaces is not installed: the typed services, the LearnPreference '
           'action and query/typed are off (./run setup or colcon build builds it)')


def available() -> bool:
    """Return whether the generated package imports (its Python module and type support)."""
    try:
        from pref_learning_interfaces.msg import Query  # noqa: F401
        from pref_learning_interfaces.action import LearnPreference  # noqa: F401
    except ImportError:
        return False
    return True


def choice_of(word: str) -> int:
    """Return the core choice of an ``Answer.srv`` choice word; ``ValueError`` if none."""
    canonical = {'a': 'A', 'b': 'B', 'same': 'same', '=': 'same'}.get(str(word).strip().lower())
    if canonical is None:
        raise ValueError(f"choice must be 'A', 'B' or 'same', got {str(word)[:40]!r}")
    return CHOICE_OF_WORD[canonical]


def query_msg(query_id: int, iteration: int, max_iterations: int, names: Sequence[str],
              pa: Any, pb: Any, stamp: Any, frame_id: str, equal_answers: bool = True,
              decimals: int = 3) -> Any:
    """Return ``pref_learning_interfaces/Query`` for the pair ``pa``, ``pb`` (core paths)."""
    from pref_learning_interfaces.msg import Query
    fa, fb = (np.asarray(p.features, dtype=float) for p in (pa, pb))
    return Query(id=int(query_id), iteration=int(iteration), max_iterations=int(max_iterations),
                 path_a=path_to_msg(pa, stamp, frame_id), path_b=path_to_msg(pb, stamp, frame_id),
                 feature_names=list(names), features_a=fa.tolist(), features_b=fb.tolist(),
                 differs=[n for n, a, b in zip(names, fa, fb)
                          if round(float(a - b), decimals) != 0.0],
                 allowed_answers=['A', 'B'] + (['same'] if equal_answers else []))


def status_msg(doc: dict, names: Sequence[str], estimate: Optional[np.ndarray],
               stop_threshold: float) -> Any:
    """Return ``pref_learning_interfaces/LearnerStatus`` from the ``query/status`` document."""
    from pref_learning_interfaces.msg import LearnerStatus
    qid = doc.get('query_id')
    return LearnerStatus(
        state=str(doc.get('state', '')), has_query=qid is not None,
        query_id=int(qid or 0), iteration=int(doc.get('iteration', 0)),
        max_iterations=int(doc.get('max_iterations', 0)), stop_threshold=float(stop_threshold),
        open_regret=float(doc.get('open_regret', 0.0)),
        equal_answers=bool(doc.get('equal_answers', True)),
        accepted=int(doc.get('accepted', 0)), rejected=int(doc.get('rejected', 0)),
        last=str(doc.get('last', '')), reason=str(doc.get('reason') or ''),
        feature_names=list(names),
        estimate=[] if estimate is None else np.asarray(estimate, float).ravel().tolist())


def plan_request(request_id: str, weights: np.ndarray, names: Sequence[str]) -> Any:
    """Return ``pref_learning_interfaces/PlanRequest`` for a (rows, features) weight matrix."""
    from pref_learning_interfaces.msg import PlanRequest
    w = np.atleast_2d(np.asarray(weights, dtype=float))
    return PlanRequest(request_id=str(request_id), feature_names=list(names),
                       rows=int(w.shape[0]), weights=w.ravel().tolist())


def request_weights(msg: Any, names: Sequence[str]) -> np.ndarray:
    """Return the weight matrix of a ``PlanRequest``; ``ValueError`` when it does not fit."""
    if list(msg.feature_names) != list(names):
        raise ValueError(f"feature names {list(msg.feature_names)} are not this planner's "
                         f'{list(names)}')
    w = np.asarray(msg.weights, dtype=float)
    if msg.rows < 1 or w.size != msg.rows * len(names):
        raise ValueError(f'{w.size} weights for {msg.rows} rows of {len(names)} features')
    if not np.all(np.isfinite(w)):
        raise ValueError('weights must be finite')
    return w.reshape(msg.rows, len(names))


def plan_reply(request_id: str, planner: str, names: Sequence[str], paths: Sequence[Any] = (),
               stamp: Any = None, frame_id: str = 'map', error: str = '') -> Any:
    """Return ``pref_learning_interfaces/PlanReply``: paths and their features, or an error."""
    from pref_learning_interfaces.msg import PlanReply
    feats = np.array([p.features for p in paths], dtype=float).reshape(len(paths), len(names))
    return PlanReply(request_id=str(request_id), planner=str(planner), error=str(error),
                     feature_names=list(names),
                     paths=[path_to_msg(p, stamp, frame_id) for p in paths],
                     features=feats.ravel().tolist())


def reply_paths(msg: Any, names: Sequence[str], rows: int) -> list:
    """Return the core paths of a ``PlanReply``; ``ValueError`` naming what does not fit."""
    if msg.error:
        raise ValueError(f'{msg.planner or "planner"}: {msg.error}')
    if list(msg.feature_names) != list(names):
        raise ValueError(f'reply feature names {list(msg.feature_names)} are not {list(names)}')
    f = np.asarray(msg.features, dtype=float)
    if len(msg.paths) != rows or f.size != rows * len(names):
        raise ValueError(f'{len(msg.paths)} paths and {f.size} features for {rows} weights')
    if not np.all(np.isfinite(f)):
        raise ValueError('reply features must be finite')
    f = f.reshape(rows, len(names))
    return [msg_to_path(p, feats) for p, feats in zip(msg.paths, f)]
