"""
PNG pictures of a query pair or a learned path, with matplotlib: the console's drawing on paper.

Everything is drawn from a ``scene`` (``display.scene``) plus paths as pose arrays, so the same
picture comes out for a lattice, a Driver or any other environment. The zones that differ are
shaded and named; a path with a time axis also gets a time strip (its position at a few times,
next to the other car's), which is how a Driver query is told apart.
"""

from __future__ import annotations

import textwrap
from typing import Mapping, Optional, Sequence

import numpy as np
from pref_learning_ros.display.scene import bounds_with, COLOURS, Scene

STRIP_TIMES = 6


def _draw_static(ax, scene: Scene, zones: Sequence[str]) -> None:
    from matplotlib.patches import Rectangle
    for x0, y0, x1, y1 in scene.get('obstacles', []):
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color='#495057', lw=0))
    for z in scene.get('zones', []):
        x0, y0, x1, y1 = z['rect']
        hot = z['name'] in zones
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=hot, lw=1.2 if hot else 0.4,
                               facecolor='#ffe066', edgecolor='#e67700' if hot else '#ced4da',
                               alpha=0.75 if hot else 1.0, zorder=1))
        if hot:
            ax.text(0.5 * (x0 + x1), 0.5 * (y0 + y1), z.get('label', z['name']), ha='center',
                    va='center', fontsize=7, color='#5c3c00', zorder=5)
    lanes = scene.get('lanes') or []
    if lanes:
        w = scene.get('lane_width', 0.17)
        b = scene['bounds']
        ax.add_patch(Rectangle((min(lanes) - 0.5 * w, b[1]), (max(lanes) - min(lanes)) + w,
                               b[3] - b[1], color='#dee2e6', lw=0, zorder=0))
        for x in lanes:
            ax.axvline(x, color='white', lw=1, ls=(0, (6, 6)), zorder=0.5)


def _draw_path(ax, poses: np.ndarray, colour: str, label: str, offset: float) -> None:
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    if p.shape[0] == 0:
        return
    ax.plot(p[:, 0] + offset, p[:, 1] + offset, color=colour, lw=2.4, label=label, zorder=3,
            solid_capstyle='round')
    ax.plot(p[-1, 0] + offset, p[-1, 1] + offset, marker='o', color=colour, ms=5, zorder=4)


def _draw_strip(ax, named: Mapping[str, np.ndarray], times: np.ndarray,
                other: Optional[Mapping]) -> None:
    """Mark positions at a few common times: the same index on every track, labelled ``t``."""
    idx = np.unique(np.linspace(0, len(times) - 1, STRIP_TIMES).round().astype(int))
    tracks = dict(named)
    if other is not None:
        tracks['other'] = np.asarray(other['poses'], dtype=float)
    for key, poses in tracks.items():
        colour = COLOURS.get(key, '#000000')
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        k = idx[idx < p.shape[0]]
        ax.scatter(p[k, 0], p[k, 1], s=22, color=colour, edgecolor='white', zorder=6)
        if key == 'other':
            ax.plot(p[:, 0], p[:, 1], color=colour, lw=1.2, ls='--', zorder=2,
                    label='other car')
    first = np.asarray(next(iter(tracks.values())), dtype=float).reshape(-1, 3)
    for k in idx[idx < first.shape[0]]:
        ax.annotate(f't={times[k]:.1f}s', (first[k, 0], first[k, 1]), xytext=(6, 0),
                    textcoords='offset points', fontsize=6, color='#343a40')


def draw(scene: Scene, paths: Mapping[str, np.ndarray], out: str, *, title: str = '',
         caption: str = '', zones: Sequence[str] = (),
         times: Optional[np.ndarray] = None) -> str:
    """
    Write a PNG of ``paths`` (``{'A': poses, 'B': poses}`` or ``{'learned': poses}``) on a scene.

    Returns ``out``. ``caption`` goes under the picture (the wording of the differences).
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    b = bounds_with(scene, list(paths.values()))
    tall = (b[3] - b[1]) > 1.8 * (b[2] - b[0])
    fig, ax = plt.subplots(figsize=(5.0, 7.0) if tall else (8.0, 5.6), dpi=110)
    try:
        _draw_static(ax, {**scene, 'bounds': b}, zones)       # the road runs the full view
        cell = scene.get('cell') or 0.0
        for k, (key, poses) in enumerate(paths.items()):
            shift = (k - 0.5 * (len(paths) - 1)) * 0.12 * cell      # A and B side by side
            _draw_path(ax, poses, COLOURS.get(key, '#000000'), f'path {key}'
                       if key in 'AB' else f'{key} path', shift)
        if times is not None:
            _draw_strip(ax, paths, np.asarray(times, dtype=float), scene.get('other'))
        if scene.get('start') is not None:
            ax.plot(*scene['start'][:2], marker='s', color='black', ms=8, zorder=7)
            ax.annotate('start', scene['start'][:2], xytext=(6, -10),
                        textcoords='offset points', fontsize=8)
        if scene.get('goal') is not None:
            ax.plot(*scene['goal'][:2], marker='*', color='black', ms=13, zorder=7)
            ax.annotate('goal', scene['goal'][:2], xytext=(6, 4), textcoords='offset points',
                        fontsize=8)
        ax.set_xlim(b[0], b[2])
        ax.set_ylim(b[1], b[3])
        ax.set_aspect('equal')
        ax.set_xlabel('x (m)')
        ax.set_ylabel('y (m)')
        ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.9)
        ax.set_title(title or scene.get('name', ''), fontsize=10)
        if caption:
            lines = textwrap.wrap(caption, 75 if tall else 110)
            fig.text(0.5, 0.01, '\n'.join(lines), ha='center', va='bottom', fontsize=7)
            fig.subplots_adjust(bottom=0.1 + 0.025 * len(lines))
        fig.subplots_adjust(right=0.78 if not tall else 0.68)
        fig.savefig(out)
    finally:
        plt.close(fig)
    return out


def render_query(scenario, path_a, path_b, out: str, pair: int = 0) -> str:
    """Write the PNG of a query: paths A and B, the zones that differ and the wording."""
    from pref_learning_ros.display.scene import scene_of
    from pref_learning_ros.display.wording import describe, feature_kinds, zones_that_differ
    names = scenario.feature_names
    kinds = feature_kinds(names, scenario.environment)
    return draw(scene_of(scenario, pair), {'A': path_a.poses, 'B': path_b.poses}, out,
                title=f'{scenario.name}: which path is better?',
                caption=describe(names, path_a.features, path_b.features, kinds,
                                 scenario.display_names()),
                zones=zones_that_differ(names, path_a.features, path_b.features, kinds),
                times=path_a.times if scenario.environment == 'driver' else None)


def render_learned(scenario, path, out: str, pair: int = 0, weights=None) -> str:
    """Write the PNG of a learned path (the optimal path of the learned weights)."""
    from pref_learning_ros.display.scene import scene_of
    caption = ''
    if weights is not None:
        caption = 'learned weights: ' + ', '.join(
            f'{n} {w:.3g}' for n, w in zip(scenario.feature_names, np.asarray(weights)))
    return draw(scene_of(scenario, pair), {'learned': path.poses}, out,
                title=f'{scenario.name}: the learned path', caption=caption,
                times=path.times if scenario.environment == 'driver' else None)
