"""
``pref-learning render``: a PNG of a query pair or a learned path, the console's drawing.

Three ways to say what to draw, on any scenario:

* ``--weights W``: the optimal path of ``W`` (a learned path); with ``--versus V`` the query
  pair ``A = path(W)``, ``B = path(V)``;
* ``--seed S --run R --query K``: query ``K`` of the simulated session ``(S, R)``, exactly as
  ``pref-learning simulate`` (and the ROS learner with the same seed and run) asks it;
* ``--seed S --run R --learned K``: the optimal path of that session's estimate after ``K``
  answers.

The session has ``--iterations`` questions (10, as ``simulate`` and the learner node), so ``K``
is 1..10 unless told otherwise. Every input is checked before any work (the scenario, the
``--out`` folder, ``K``); a scenario with a cached bank (Driver) says so on stderr and shows a
progress bar when it builds it the first time.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any, Optional

import numpy as np
from pref_learning_ros.core.model import check_weights
from pref_learning_ros.display.render import render_learned, render_query
from pref_learning_ros.errors import InputError


def _weights(text: str, dim: int, name: str) -> np.ndarray:
    parts = [p for p in text.replace(',', ' ').split() if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f'{name} must be numbers separated by commas, got {text!r}') from None
    try:
        return check_weights(values, dim, name=name)
    except ValueError as exc:
        raise InputError(str(exc)) from None


def add_parser(sub: Any, **options: Any) -> argparse.ArgumentParser:
    """Add the ``render`` subcommand to ``pref-learning``'s subparsers (``options``: its own)."""
    rp = sub.add_parser('render', help='write a PNG of a query pair or a learned path',
                        **options)
    rp.add_argument('--scenario', default='mobile-s', help='bundled name or scenario file')
    rp.add_argument('--start-goal', type=int, help='start-goal pair (default: 0, or the '
                    "session's)")
    rp.add_argument('--out', required=True, help='the PNG file to write')
    rp.add_argument('--weights', help='comma-separated weights: draw their optimal path')
    rp.add_argument('--versus', help='with --weights: path B of a query pair')
    rp.add_argument('--seed', type=int, default=0, help='session: base seed')
    rp.add_argument('--run', type=int, default=0, help='session: run index')
    rp.add_argument('--query', type=int, help='session: draw query K (1-based)')
    rp.add_argument('--learned', type=int, help='session: the learned path after K answers')
    rp.add_argument('--iterations', type=int, default=DEFAULT_ITERATIONS,
                    help='session: its number of questions, so K <= this')
    rp.set_defaults(func=cmd_render)
    return rp


DEFAULT_ITERATIONS = 10


def _check_inputs(args: argparse.Namespace) -> None:
    """Refuse what cannot be drawn or written, before the scenario costs anything."""
    modes = [args.weights is not None, args.query is not None, args.learned is not None]
    if sum(modes) != 1:
        raise InputError('give exactly one of --weights, --query K or --learned K')
    if args.versus is not None and args.weights is None:
        raise InputError('--versus needs --weights (path A)')
    if not args.out.lower().endswith('.png'):
        raise InputError(f'--out must name a .png file, got {args.out!r}')
    folder = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(folder):
        raise InputError(f'cannot write {args.out}: folder {folder} does not exist')
    if not os.access(folder, os.W_OK):
        raise InputError(f'cannot write {args.out}: folder {folder} is not writable')
    if args.iterations < 1:
        raise InputError(f'--iterations must be >= 1, got {args.iterations}')
    for name in ('query', 'learned'):
        k = getattr(args, name)
        if k is not None and not 1 <= k <= args.iterations:
            raise InputError(f'--{name} {k} is not in the session: it asks questions 1..'
                             f'{args.iterations} (--iterations {args.iterations})')


def _prepare(scen: Any) -> None:
    """Load a scenario's cached bank up front, and say so: building it takes minutes."""
    from pref_learning_ros.environments.base import Scenario
    if type(scen).prepare is not Scenario.prepare:
        print(f'render: {scen.name}: loading the cached trajectory pool and bank (the first '
              'time it is built: minutes, with a progress bar)', file=sys.stderr, flush=True)
        scen.prepare(progress=True)


def _session(scen: Any, args: argparse.Namespace, k: int, pair: Optional[int]) -> tuple:
    """Return ``(record, bank, pair)`` of the simulated session's first ``k`` answers."""
    from pref_learning_ros.experiments.simulation import run_once, run_streams, SimulationConfig
    cfg = SimulationConfig(seed=args.seed, iterations=k, pair=pair)
    rec = run_once(scen, cfg, args.run)
    bank = scen.run_bank(rec['start_goal'], run_streams(args.seed, args.run).bank,
                         scen.bank_size)
    return rec, bank, rec['start_goal']


def cmd_render(args: argparse.Namespace) -> int:
    """Draw what the arguments name and write the PNG; bad input raises ``InputError``."""
    from pref_learning_ros.environments import load_scenario
    _check_inputs(args)
    scen = load_scenario(args.scenario)
    _prepare(scen)
    try:
        _draw(scen, args)
    except OSError as exc:                       # the disk, not the drawing: one line, exit 3
        raise InputError(f'cannot write {args.out}: {exc.strerror or exc}') from None
    print(f'wrote {args.out}')
    return 0


def _draw(scen: Any, args: argparse.Namespace) -> None:
    """Draw the checked request of ``cmd_render`` into ``args.out``."""
    if args.weights is not None:
        pair = args.start_goal or 0
        planner = scen.planner(pair)
        w = _weights(args.weights, scen.dim, '--weights')
        if args.versus is None:
            render_learned(scen, planner.optimal_path(w), args.out, pair, weights=w)
        else:
            v = _weights(args.versus, scen.dim, '--versus')
            render_query(scen, planner.optimal_path(w), planner.optimal_path(v), args.out,
                         pair)
    elif args.query is not None:
        rec, bank, pair = _session(scen, args, args.query, args.start_goal)
        i, j = rec['queries'][args.query - 1]
        render_query(scen, bank.paths[bank.path_of[i]], bank.paths[bank.path_of[j]],
                     args.out, pair)
    else:
        rec, _, pair = _session(scen, args, args.learned, args.start_goal)
        w = np.asarray(rec['estimates'][-1])
        render_learned(scen, scen.planner(pair).optimal_path(w), args.out, pair, weights=w)
