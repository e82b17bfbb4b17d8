"""
The interface every environment offers to the learners, the experiments and the nodes.

An environment is a scenario object: a checked description of one task (a facility map and its
start-goal pairs, or a driving situation) that knows its features, its weight space and how to
plan. The learners never see it; they get a ``Bank`` and feature arrays. The experiments and the
nodes talk to it only through the members below. A new environment is one subpackage with a
class derived from ``Scenario`` and one loader registered in ``environments.loading``.

Required: ``name``, ``sense``, ``weight_space``, ``feature_names``, ``start_goal_pairs`` and
``planner(pair)``, a ``Planner`` (``optimal_path``, ``optimal_paths`` and ``batch_exact``,
whether a batch plans each weight bit for bit as alone). The optional pieces have working
defaults here, so callers never probe with ``hasattr``:

- ``run_bank``: the bank Ω of one run (default: sample weights, plan each exactly);
- ``lookup_pool``: random trajectories the planner looks up (default: none);
- ``pair_pool``: the candidate pairs of the sample-based methods (default: all bank pairs);
- ``prepare``: build caches once before many runs (default: nothing to build);
- ``build_caches``: the ``bank build`` subcommand's work (default: nothing to build);
- ``describe``: what ``pref-learning check`` prints (default: one line of sizes);
- ``display_names``: each zone's name for a person, its ``label:`` (default: none).
"""

from __future__ import annotations

import abc
from typing import Any, Optional, Protocol, Sequence

import numpy as np
from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.model import Path, Sense, WeightSpace

__all__ = ['Planner', 'Scenario']


class Planner(Protocol):
    """
    Optimal paths for weights, on one start-goal pair of one scenario.

    ``batch_exact``: whether ``optimal_paths(W)[k]`` is bit for bit ``optimal_path(W[k])`` for
    every batch, so that callers may plan many weights at once without changing a result (the
    Driver planner: yes; the lattice planners' batched Dijkstra sums edge costs by a matrix
    product whose rounding depends on the batch, so a near-tie may break otherwise: no).
    """

    batch_exact: bool

    def optimal_path(self, weights: np.ndarray) -> Path:
        """Return the optimal path for one weight vector."""

    def optimal_paths(self, weights: np.ndarray) -> list[Path]:
        """Return the optimal path of each row of ``weights`` (many at once)."""


class Scenario(abc.ABC):
    """Base class of every environment's scenario (see the module docstring)."""

    name: str
    sense: Sense
    weight_space: WeightSpace
    bank_size: int
    p: float
    source: str
    description: str
    start_goal_pairs: Sequence[Any]

    @property
    @abc.abstractmethod
    def feature_names(self) -> tuple[str, ...]:
        """Return the feature names, in the order of every feature and weight vector."""

    def display_names(self) -> dict[str, str]:
        """Return ``{zone name: display name}`` for the zones given a ``label:`` (default none)."""
        return {}

    @property
    def dim(self) -> int:
        """Return the number of features (and weights)."""
        return len(self.feature_names)

    @property
    def environment(self) -> str:
        """Return the ``environment:`` key of the scenario files this environment reads."""
        return type(self).ENVIRONMENT  # type: ignore[attr-defined]

    @abc.abstractmethod
    def planner(self, pair: int = 0) -> Planner:
        """Return the planner of start-goal pair ``pair``."""

    def run_bank(self, pair: int, rng: np.random.Generator, n: int) -> Bank:
        """Return Ω for one run: ``n`` weights drawn with ``rng``, each with its optimal path."""
        weights = self.weight_space.sample(rng, n)
        return Bank.build(weights, self.planner(pair).optimal_paths(weights), self.sense)

    def lookup_pool(self) -> Optional[Any]:
        """Return the pool of random trajectories the planner looks up, or None."""
        return None

    def pair_pool(self, pair: int, bank: Bank) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the sample-based methods' candidate pairs as two feature arrays (A, B).

        The default is every pair of distinct bank paths, as the paper did for Mobile.
        """
        i, j = np.triu_indices(bank.n_paths, k=1)
        feats = bank.features
        return feats[i], feats[j]

    def prepare(self, jobs: int = 1, progress: bool = False) -> None:
        """Build what many runs share (cached banks) once, before the runs start."""

    def build_caches(self, jobs: int = 1, progress: bool = False,
                     rebuild: bool = False) -> Optional[str]:
        """Build the scenario's disk caches; return a one-line summary, or None if it has none."""
        return None

    def describe(self) -> str:
        """Return what ``pref-learning check`` prints about this scenario."""
        return (f'{self.name}: {self.sense.name.lower()} task, d = {self.dim} '
                f"({', '.join(self.feature_names)}), weights: {self.weight_space.kind}, "
                f'|Omega| = {self.bank_size} per run')
