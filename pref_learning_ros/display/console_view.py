"""
The console's view model: the learner's summary, paths, status and learned plan -> one page state.

ROS-free: the console node turns messages into dicts and arrays and calls these methods; each
call updates a ``ConsoleState`` (which wakes the page's event stream). A query is shown only
once its summary and both paths carry the same stamp, so the page never mixes two queries.
"""

from __future__ import annotations

from typing import Any, Mapping, Optional

import numpy as np
from pref_learning_ros.display.console_server import ConsoleState
from pref_learning_ros.display.scene import coarsen, COLOURS, path_json, rects_of, scene_of
from pref_learning_ros.display.wording import (describe, feature_kinds, vector_of,
                                               zones_that_differ)
from pref_learning_ros.environments.base import Scenario

STAMP_TOL = 1e-6


class ConsoleView:
    """Collects what the learner publishes and keeps ``state`` ready for the page."""

    def __init__(self, state: ConsoleState, scenario: Scenario, pair: int = 0) -> None:
        self.state = state
        self.names = scenario.feature_names
        self.kinds = feature_kinds(self.names, scenario.environment)
        self.labels = scenario.display_names()
        self._equal = False                      # the learner's status says it takes 'same'
        self.scene = scene_of(scenario, pair)
        self._summary: Optional[dict[str, Any]] = None
        self._paths: dict[str, tuple[np.ndarray, Optional[np.ndarray], float]] = {}
        self._regret: dict[int, float] = {}
        self._plan: Optional[dict[str, Any]] = None
        state.update(scene=self.scene, colours=COLOURS, query=None, done=None, status={},
                     regret=[], undo_id=None, learned=None,
                     learner={'alive': None, 'reason': 'no learner heard yet'})

    def vector(self, features: Mapping[str, Any]) -> np.ndarray:
        """Return a summary's ``{name: value}`` (non-zero entries only) as a full vector."""
        return vector_of(self.names, features)

    # -- inputs -------------------------------------------------------------------------------
    def on_summary(self, doc: Mapping[str, Any]) -> None:
        """Take a query summary, or the learner's ``done`` summary (``query_id`` null)."""
        if doc.get('query_id') is None:
            n = int(doc.get('iterations', 0))
            self._summary = None
            self.state.update(query=None, done={'reason': str(doc.get('reason', '')),
                                                'iterations': n},
                              undo_id=n if n > 0 else None)
            return
        self.vector(doc.get('A', {}))                    # raise before storing a bad summary
        self.vector(doc.get('B', {}))
        self._summary = dict(doc)
        self._assemble()

    def on_path(self, which: str, poses: np.ndarray, times: Optional[np.ndarray],
                stamp: float) -> None:
        """Take ``query/path_a`` (``which='A'``) or ``query/path_b`` as arrays."""
        if which not in ('A', 'B'):
            raise ValueError(f"which must be 'A' or 'B', got {which!r}")
        path_json(poses, times)                          # raise on non-finite poses
        self._paths[which] = (np.asarray(poses, float), times, float(stamp))
        self._assemble()

    def on_learner(self, alive: Optional[bool], reason: str) -> None:
        """Take the liveliness verdict: ``False`` shows the learner gone and stops answers."""
        self.state.update(learner={'alive': alive, 'reason': reason})

    def on_status(self, doc: Mapping[str, Any]) -> None:
        """Take the learner's status: the open regret per answer, or a restart (building)."""
        state, it = doc.get('state'), int(doc.get('iteration', 0) or 0)
        if 'equal_answers' in doc and bool(doc['equal_answers']) != self._equal:
            self._equal = bool(doc['equal_answers'])
            query = self.state.snapshot()[1].get('query')
            if query:
                self.state.update(query={**query, 'equal_answers': self._equal})
        if state == 'building':                          # a (re)started learner
            self._regret, self._summary, self._paths, self._plan = {}, None, {}, None
            self.state.update(status=dict(doc), regret=[], query=None, done=None,
                              undo_id=None, learned=None)
            return
        self._regret = {k: v for k, v in self._regret.items() if k <= it}
        if doc.get('open_regret') is not None:
            self._regret[it] = float(doc['open_regret'])
        self.state.update(status=dict(doc), regret=sorted([k, v] for k, v in
                                                          self._regret.items()))

    def on_plan(self, poses: np.ndarray, times: Optional[np.ndarray]) -> None:
        """Take the planner's ``plan`` (the optimal path of the latest estimate)."""
        self._plan = path_json(poses, times)

    def on_plan_label(self, label: str) -> None:
        """Take ``plan/features``' label (``plan estimate <k>``): the plan is estimate ``k``'s."""
        parts = label.split()
        if self._plan is None or len(parts) != 3 or not parts[2].isdigit():
            return
        self.state.update(learned={**self._plan, 'iteration': int(parts[2])})

    def on_grid(self, occupied: np.ndarray, resolution: float,
                origin: tuple[float, float]) -> None:
        """Draw the planner's map instead of the scenario file's obstacles."""
        occ = np.asarray(occupied) > 0
        h, w = occ.shape
        drawn, cell = coarsen(occ, resolution)          # bounded, whatever the map's size
        self.scene = {**self.scene, 'obstacles': rects_of(drawn, cell, origin),
                      'bounds': [origin[0], origin[1], origin[0] + w * resolution,
                                 origin[1] + h * resolution]}
        self.state.update(scene=self.scene)

    # -- the query ----------------------------------------------------------------------------
    def _assemble(self) -> None:
        doc = self._summary
        if doc is None or 'A' not in self._paths or 'B' not in self._paths:
            return
        stamps = [self._paths['A'][2], self._paths['B'][2]]
        if abs(stamps[0] - stamps[1]) > STAMP_TOL or (
                'stamp' in doc and abs(float(doc['stamp']) - stamps[0]) > STAMP_TOL):
            return
        fa, fb = self.vector(doc.get('A', {})), self.vector(doc.get('B', {}))
        it = int(doc.get('iteration', 0))
        query = {
            'id': int(doc['query_id']), 'iteration': it,
            'max_iterations': int(doc.get('max_iterations', 0)),
            'stamp': float(doc.get('stamp', stamps[0])),
            'A': path_json(*self._paths['A'][:2]), 'B': path_json(*self._paths['B'][:2]),
            'wording': describe(self.names, fa, fb, self.kinds, self.labels),
            'zones': zones_that_differ(self.names, fa, fb, self.kinds),
            'equal_answers': bool(doc.get('equal_answers', self._equal)),
        }
        self.state.update(query=query, done=None, undo_id=it if it > 0 else None)
