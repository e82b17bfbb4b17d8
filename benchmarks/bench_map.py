#!/usr/bin/env python3
"""
Benchmark the map environment at the size of Nav2's example warehouse.

A 1,700 x 1,000-cell map at 0.03 m (51 x 30 m: walls, thin rack rows, pillars, six zones) is
planned at 0.25 m with 8 headings. Printed: the lattice build time, the time to build Ω of
200 optimal paths (lattice included), the median answer -> next query time of a learning
session on that Ω, and the process's peak memory. Targets (issue 10): Ω ≤ 10 s on 2 cores,
answer -> query ≤ 50 ms median, memory ≤ 2 GB.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np
from pref_learning_ros.core.bank import Bank
from pref_learning_ros.core.learning import Learner
from pref_learning_ros.core.lookahead import LookaheadLearner, VARIANTS
from pref_learning_ros.core.methods import DEFAULT_METHOD, LOOKAHEAD_METHODS
from pref_learning_ros.core.session import Session
from pref_learning_ros.core.users import DeterministicUser, SimulatedUser
from pref_learning_ros.environments.map.lattice import MapLattice
from pref_learning_ros.environments.map.loader import cone_space
from pref_learning_ros.environments.map.mapfile import GridMap
from pref_learning_ros.environments.map.planner import MapPlanner

W, H, RES = 1700, 1000, 0.03


def warehouse() -> tuple[GridMap, np.ndarray, tuple[str, ...]]:
    """Return a synthetic warehouse map (values[y, x]) with six rectangular zones."""
    v = np.zeros((H, W), np.int8)
    v[:12], v[-12:], v[:, :12], v[:, -12:] = 100, 100, 100, 100
    for x0 in range(250, 1500, 110):                 # rack rows: 0.06 m thin steel + gaps
        for y0 in (150, 560):
            v[y0:y0 + 300, x0:x0 + 2] = 100
            v[y0:y0 + 300, x0 + 40:x0 + 42] = 100
            v[y0 + 140:y0 + 160, x0:x0 + 42] = 0     # a cross gap in each rack
    v[480:500, 100:700] = 100                         # a wall with doors
    v[480:500, 300:360] = 0
    for x in range(200, 1600, 300):                   # pillars
        v[880:900, x:x + 20] = 100
    v[-120:-12, -200:-12] = -1                        # unmapped corner
    zone_of = np.full((H, W), -1, np.int32)
    zone_of[12:150, 12:-12] = 0                       # main aisle
    zone_of[150:480, 12:230] = 1                      # dock
    zone_of[470:530, 230:1500] = 2                    # cross aisle
    zone_of[860:988, 12:900] = 3                      # pedestrian walkway
    zone_of[530:860, 1500:1688] = 4                   # charging
    zone_of[150:460, 700:900] = 5                     # fragile goods
    names = ('main_aisle', 'dock', 'cross_aisle', 'walkway', 'charging', 'fragile')
    return GridMap(v, RES, (-5.0, -3.0, 0.0)), zone_of, names


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--bank', type=int, default=200)
    ap.add_argument('--answers', type=int, default=40)
    ap.add_argument('--jobs', type=int, default=2, help='processes planning Ω (default 2)')
    ap.add_argument('--method', default=DEFAULT_METHOD,
                    help=f'learner of the session (default {DEFAULT_METHOD}, the node default)')
    args = ap.parse_args()
    grid, zone_of, names = warehouse()
    t0, c0 = time.perf_counter(), cpu()
    lat = MapLattice(grid, zone_of, names, 0.25, 0.3, 8, speed=0.5, rotation_time=4.0)
    t_lat = time.perf_counter() - t0
    start = grid.local_to_world(1.0, 1.0)
    goal = grid.local_to_world(40.0, 26.0)
    planner = MapPlanner(lat, (float(start[0]), float(start[1]), 0.0),
                         (float(goal[0]), float(goal[1])))
    t_planner = time.perf_counter() - t0
    space = cone_space(lat.dim, 0.5, {}, 'bench')
    rng = np.random.default_rng(0)
    weights = space.sample(rng, args.bank)
    paths = planner.optimal_paths(weights, jobs=args.jobs)
    bank = Bank.build(weights, paths, planner.sense)
    t_bank, c_bank = time.perf_counter() - t0, cpu() - c0
    print(f'map {W}x{H} at {RES} m; lattice {lat.nx}x{lat.ny}x{lat.headings} = {lat.n_states} '
          f'states, {lat.n_edges} edges, {int(lat.node_free.sum())} free nodes')
    print(f'lattice build            {t_lat:7.2f} s')
    print(f'planner (reachability)   {t_planner - t_lat:7.2f} s')
    print(f'{args.bank} optimal paths     {t_bank - t_planner:7.2f} s '
          f'({1e3 * (t_bank - t_planner) / args.bank:.1f} ms each)')
    print(f'Omega of {args.bank} total       {t_bank:7.2f} s wall with {args.jobs} processes '
          f'(target <= 10 s); {c_bank:.2f} s CPU in all processes; {bank.n_paths} distinct '
          f'paths, {int(np.mean([len(p.poses) for p in paths]))} poses per path on average')
    print(f'load average while running: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores')
    user = SimulatedUser(space.sample(rng, 1)[0], planner.sense, DeterministicUser(),
                         np.random.default_rng(1))
    learner = (LookaheadLearner(bank, VARIANTS[args.method]) if args.method in LOOKAHEAD_METHODS
               else Learner(bank, p=0.85, method=args.method, seed=0))
    session = Session(learner, args.answers)
    lat_ms = []
    while not session.done:
        q = session.current
        choice = user.choose(bank.paths[bank.path_of[q.i]].features,
                             bank.paths[bank.path_of[q.j]].features)
        t1 = time.perf_counter()
        session.submit(q.id, choice)
        lat_ms.append(1e3 * (time.perf_counter() - t1))
    print(f'answer -> next query     median {np.median(lat_ms):.2f} ms, max '
          f'{np.max(lat_ms):.2f} ms over {len(lat_ms)} answers with {args.method} '
          '(target <= 50 ms median)')
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    child = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f'peak memory (max RSS)    {peak:7.0f} MiB in the main process, {child:.0f} MiB in '
          'the largest worker (forked: shares the lattice pages; target <= 2048 MiB)')


def cpu() -> float:
    """Return the CPU seconds used by this process and its finished children."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


if __name__ == '__main__':
    main()
