#!/usr/bin/env python3
"""
Draw the pictures of ``docs/map.md``: a query on the bundled facility, and its preference mask.

A simulated user (hidden weights from the facility's weight space, seed 0) answers three
maximum-regret queries; the figure shows the fourth query (A blue, B orange) over the map and
zones, and the preference mask of the estimate after those answers.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from pref_learning_ros.core.learning import Learner  # noqa: E402
from pref_learning_ros.environments import load_scenario  # noqa: E402
from pref_learning_ros.environments.map.mask import preference_mask  # noqa: E402


def extent(scen):
    g = scen.grid
    return (g.origin[0], g.origin[0] + g.width * g.resolution,
            g.origin[1], g.origin[1] + g.height * g.resolution)


def main() -> None:
    out = Path(__file__).resolve().parent.parent / 'docs' / 'img'
    out.mkdir(parents=True, exist_ok=True)
    scen = load_scenario('facility')
    rng = np.random.default_rng(0)
    truth = scen.weight_space.sample(rng, 1)[0]
    bank = scen.run_bank(0, rng, scen.bank_size)
    learner = Learner(bank, p=scen.p, seed=0)
    for _ in range(3):
        q = learner.select()
        fa, fb = learner.query_features(q)
        learner.answer(q.id, 0 if fa @ truth <= fb @ truth else 1)
    q = learner.select()
    pa, pb = (bank.paths[bank.path_of[k]] for k in (q.i, q.j))
    ext = extent(scen)

    fig, ax = plt.subplots(figsize=(9, 5.6))
    ax.imshow(np.where(scen.grid.blocked, 0.2, 1.0), cmap='gray', vmin=0, vmax=1,
              origin='lower', extent=ext)
    zones = np.ma.masked_less(scen.zone_of.astype(float), 0)
    ax.imshow(zones, cmap='tab10', alpha=0.35, origin='lower', extent=ext, vmin=0, vmax=9)
    for k, name in enumerate(scen.zone_names):
        my, mx = np.nonzero(scen.zone_of == k)
        x, y = scen.grid.cell_to_world(mx.mean(), my.mean())
        ax.text(float(x), float(y), name, ha='center', va='center', fontsize=8)
    for path, colour, label in ((pa, '#1f77b4', 'A'), (pb, '#ff7f0e', 'B')):
        ax.plot(path.poses[:, 0], path.poses[:, 1], color=colour, lw=2.5, label=label)
    sg = scen.start_goal_pairs[0]
    ax.plot(*sg.start[:2], 'g>', ms=12, label='start')
    ax.plot(*sg.goal, 'ro', ms=10, label='goal')
    ax.set_title(f'facility: query {q.id} (after {learner.iteration} answers)')
    ax.set_xlabel('x (m, map frame)')
    ax.set_ylabel('y (m)')
    ax.legend(loc='upper right', fontsize=8)
    fig.tight_layout()
    fig.savefig(out / 'map_query.png', dpi=90)
    plt.close(fig)

    mask, low = preference_mask(scen.map_lattice, learner.estimate(), scen.mask_costs)
    fig, ax = plt.subplots(figsize=(9, 5.6))
    im = ax.imshow(np.ma.masked_less(mask.astype(float), 0), cmap='viridis', origin='lower',
                   extent=ext, vmin=0, vmax=max(int(mask.max()), 1))   # 99 at most
    ax.set_facecolor('#444444')
    fig.colorbar(im, ax=ax, label=f'mask value (0 = the cheapest rate, {low:.3g} per metre; '
                 f'{scen.mask_costs.planner})')
    ax.set_title('preference_mask of the estimate (grey: -1, left to Nav2)')
    ax.set_xlabel('x (m, map frame)')
    ax.set_ylabel('y (m)')
    fig.tight_layout()
    fig.savefig(out / 'map_mask.png', dpi=90)
    plt.close(fig)
    print(f'wrote {out}/map_query.png and map_mask.png')


if __name__ == '__main__':
    main()
