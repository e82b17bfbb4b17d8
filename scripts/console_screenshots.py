"""
Screenshots of the operator console and the PNGs ``pref-learning render`` writes, for the docs.

The console's page is served by its own server and view model (``display.console_server``,
``display.console_view``), fed with the core session's query ``K`` (the same query the ROS
learner asks with that seed and run) and the open regret after each earlier answer, then opened
in Debian's chromium with the browser test's Playwright setup (``test/ros/chromium.py``).

    .venv/bin/python scripts/console_screenshots.py [--out docs/images] [--console-only]

Beside the pictures it writes ``pictures.json``: for each picture the command that made it, the
learner (``DEFAULT_METHOD``) and a fingerprint of what it draws (``drawn``: the features of the
paths shown). ``test/test_docs.py`` recomputes the Mobile-S fingerprints and checks every
learner, so a picture that no longer shows what its caption says fails a test.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import json
import pathlib
import sys
import time

import numpy as np
from pref_learning_ros.cli import main as cli_main
from pref_learning_ros.core.methods import DEFAULT_METHOD
from pref_learning_ros.display.console_server import ConsoleServer, ConsoleState
from pref_learning_ros.display.console_view import ConsoleView
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import run_once, run_streams, SimulationConfig

ROOT = pathlib.Path(__file__).resolve().parent.parent


def chromium():
    """Return the browser test's helper module (``test/ros/chromium.py``)."""
    sys.path.insert(0, str(ROOT / 'test' / 'ros'))
    return importlib.import_module('chromium')


LAPTOP, PHONE = (1366, 768), (390, 844)
# file name, scenario, run, query K, window size, the learner gone
SHOTS = [('console-mobile-s', 'mobile-s', 0, 3, LAPTOP, False),
         ('console-mobile-s-phone', 'mobile-s', 0, 3, PHONE, False),
         ('console-driver', 'driver', 0, 3, LAPTOP, False),
         ('console-learner-gone-phone', 'mobile-s', 0, 3, PHONE, True)]


RENDERS = [('render-query-mobile-s.png', 'mobile-s', 0, 'query', 3),
           ('render-learned-mobile-s.png', 'mobile-s', 0, 'learned', 10),
           ('render-query-driver.png', 'driver', 0, 'query', 3)]


def drawn(name: str, run: int, what: str, k: int) -> dict:
    """Return the manifest entry of a picture of query ``k`` (or the path learned after ``k``)."""
    scen = load_scenario(name)
    rec = run_once(scen, SimulationConfig(seed=0, iterations=k), run)
    if what == 'learned':
        w = np.asarray(rec['estimates'][-1])
        feats = [scen.planner(rec['start_goal']).optimal_path(w).features]
    else:
        bank = scen.run_bank(rec['start_goal'], run_streams(0, run).bank, scen.bank_size)
        i, j = rec['queries'][k - 1]
        feats = [bank.paths[bank.path_of[i]].features, bank.paths[bank.path_of[j]].features]
    text = json.dumps([name, run, what, k, np.round(np.asarray(feats), 6).tolist()])
    return {'scenario': name, 'run': run, what: k, 'method': DEFAULT_METHOD,
            'drawn': hashlib.sha256(text.encode()).hexdigest()[:16]}


def render_argv(name: str, run: int, what: str, k: int, path: pathlib.Path) -> list[str]:
    return ['--scenario', name, '--run', str(run), f'--{what}', str(k), '--out', str(path)]


def _nonzero(names, f):
    return {n: round(float(v), 3) for n, v in zip(names, f) if abs(v) > 0}


def feed(view: ConsoleView, scen, run: int, k: int, iterations: int = 10) -> None:
    """Show query ``k`` of the core session ``(seed 0, run)`` with its regret history."""
    rec = run_once(scen, SimulationConfig(seed=0, iterations=k), run)
    bank = scen.run_bank(rec['start_goal'], run_streams(0, run).bank, scen.bank_size)
    i, j = rec['queries'][k - 1]
    pa, pb = bank.paths[bank.path_of[i]], bank.paths[bank.path_of[j]]
    stamp = time.time()
    for it, value in enumerate(rec['open_regret'][:k - 1], start=1):
        view.on_status({'state': 'asking', 'iteration': it, 'open_regret': value,
                        'max_iterations': iterations})
    view.on_path('A', pa.poses, pa.times, stamp)
    view.on_path('B', pb.poses, pb.times, stamp)
    view.on_summary({'query_id': k, 'iteration': k - 1, 'max_iterations': iterations,
                     'stamp': stamp, 'A': _nonzero(scen.feature_names, pa.features),
                     'B': _nonzero(scen.feature_names, pb.features)})


def screenshot(file: str, name: str, run: int, k: int, size: tuple[int, int], gone: bool,
               out: pathlib.Path) -> pathlib.Path:
    """Serve query ``k`` of scenario ``name`` and photograph the page at ``size``."""
    scen = load_scenario(name)
    state = ConsoleState()
    view = ConsoleView(state, scen, run % len(scen.start_goal_pairs))
    feed(view, scen, run, k)
    view.on_learner(True, '')
    server = ConsoleServer(state, lambda text: None, port=0).start()
    path = out / f'{file}.png'
    try:
        with chromium().browser_context(*size) as ctx:
            page = ctx.new_page()
            page.goto(server.url)
            page.wait_for_selector(f'body[data-query="{k}"]', timeout=20000)
            if gone:
                view.on_learner(False, 'the learner has stopped (no sign of it for 0.6 s)')
                page.wait_for_selector('body[data-learner="gone"]', timeout=20000)
                page.click('#btn-A', force=True)
            page.wait_for_timeout(800 if scen.environment == 'driver' else 200)
            page.screenshot(path=str(path))
    finally:
        server.stop()
    return path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--out', default=str(ROOT / 'docs' / 'images'))
    ap.add_argument('--console-only', action='store_true',
                    help='only the console screenshots, not the render PNGs')
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    why = chromium().missing()
    if why:
        print(f'cannot take screenshots: {why}', file=sys.stderr)
        return 1
    manifest_file = out / 'pictures.json'
    manifest = json.loads(manifest_file.read_text()) if manifest_file.exists() else {}
    for shot in SHOTS:
        print(f'wrote {screenshot(*shot, out)}')
        file, name, run, k = shot[:4]
        manifest[f'{file}.png'] = {'command': '.venv/bin/python scripts/console_screenshots.py',
                                   **drawn(name, run, 'query', k)}
    for file, name, run, what, k in ([] if args.console_only else RENDERS):
        argv = render_argv(name, run, what, k, out / file)
        if cli_main(['render'] + argv) != 0:
            return 1
        shown = ' '.join(argv[:-1] + [file])
        manifest[file] = {'command': f'.venv/bin/pref-learning render {shown}',
                          **drawn(name, run, what, k)}
    (out / 'pictures.json').write_text(json.dumps(manifest, indent=1, sort_keys=True) + '\n')
    print(f'{len(SHOTS)} console screenshots and {len(RENDERS)} renders; {out / "pictures.json"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
