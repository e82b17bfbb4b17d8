#!/usr/bin/env python3
"""
Print the distribution behind docs/map.md's cost-composition figures (preference mask vs Nav2).

For four maps (the bundled facility and depot, a warehouse with real-size 2.4 m aisles, a small
test map), both start-goal pairs, ``--weights`` weight vectors drawn from each scenario's weight
space and three planners (NavFn-, Smac 2D-, Theta*-like on Nav2's composed costs: static +
inflation + keepout max; ``test/nav2_reference.py``), it prints how much dearer under the learned
weights the planner's path is than ``preferred_plan`` (median, p90, max, share within 5 %), for
the mask and for the previous absolute-rate encoding, and the clearance checks. Usage::

    nice -n 10 .venv/bin/python scripts/mask_cost_check.py [--weights 20] [--seed 1]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / 'test'))

from mask_check import (aisles_map, check_case, facility_map, MapCase,  # noqa: E402
                        scenario_map, summary)
from nav2_reference import base_costmap, Inflation, plan_cells  # noqa: E402
import numpy as np  # noqa: E402
from pref_learning_ros.environments.map.loader import cone_space  # noqa: E402

PLANNERS = ('navfn', 'smac_2d', 'theta_star')


def maps(folder: Path) -> list[MapCase]:
    """Return the four maps of the check."""
    from test_map_mask import make_facility
    small = make_facility(folder / 'small', 0.1)
    g = small.grid
    pair = (tuple(float(c) for c in g.local_to_world(0.35, 0.35)) + (0.0,),
            tuple(float(c) for c in g.local_to_world(3.65, 2.15)))
    return [facility_map(),
            scenario_map(ROOT / 'config' / 'scenarios' / 'depot.yaml', 'depot',
                         Inflation(0.25, 0.55, 3.0)),
            aisles_map(folder / 'aisles', racks=5, length=8.0),
            MapCase('small', small, [pair], Inflation(0.1, 0.3, 5.0))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    ap.add_argument('--weights', type=int, default=20, help='weight vectors per map')
    ap.add_argument('--seed', type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    t0 = time.time()
    rows: list[tuple[str, str, object]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in maps(Path(tmp)):
            lat = case.lattice
            g = lat.grid
            base = base_costmap(g.blocked, g.resolution, case.inflation)
            weights = cone_space(lat.dim, lat.speed, None, case.name).sample(rng, args.weights)
            print(f'{case.name}: {g.width}x{g.height} cells at {g.resolution:g} m, '
                  f'{len(case.pairs)} pairs, zones {lat.feature_names[:-1]}, inflation '
                  f'{case.inflation}', flush=True)
            for pair in range(len(case.pairs)):
                s, t = (tuple(int(c) for c in g.world_to_cell(*xy[:2]))
                        for xy in case.pairs[pair])
                for planner in PLANNERS:
                    plain = plan_cells(base, s, t, planner)
                    for w in weights:
                        rows.append((case.name, planner,
                                     check_case(case, pair, w, planner, base, plain)))
    print(f'\n{len(rows)} cases in {time.time() - t0:.0f} s; load average '
          f'{os.getloadavg()[0]:.1f}\n')
    groups = [('all', lambda r: True)]
    groups += [(p, lambda r, p=p: r[1] == p) for p in PLANNERS]
    groups += [(m, lambda r, m=m: r[0] == m) for m in dict.fromkeys(r[0] for r in rows)]
    for name, keep in groups:
        sel = [r[2] for r in rows if keep(r)]
        inside = [x.rel for x in sel if x.saturated == 0]
        print(f'{name:>11} mask: {summary([x.rel for x in sel])}')
        if inside:
            print(f'{"":>11}   in range: {summary(inside)}')
        print(f'{"":>11}  vs turn-free optimum: {summary([x.rel_free for x in sel])}')
        print(f'{"":>11}  old: {summary([x.rel_old for x in sel])}')
        print(f'{"":>11}  old vs turn-free optimum: {summary([x.rel_old_free for x in sel])}')
    res = [r[2] for r in rows]
    shrunk = np.mean([x.saturated > 0 for x in res])
    print(f"\nbeyond the planner's range (shrunk): {shrunk:.0%} of cases")
    print(f'costmap equal to no-mask on every mask-0 cell: '
          f'{np.mean([x.same_as_base for x in res]):.0%} of cases')
    lost = np.mean([x.clear_old < x.clear_none - 1e-9 for x in res])
    print(f'path closer to a wall than with no mask: old encoding in {lost:.0%} of cases, '
          f'median min clearance {np.median([x.clear_old for x in res]):.2f} m vs '
          f'{np.median([x.clear_none for x in res]):.2f} m with no mask')


if __name__ == '__main__':
    main()
