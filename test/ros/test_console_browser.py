"""
The operator console in a real headless Chromium: planner, learner and console on Mobile-S.

The page must draw both paths in their colours, take A, show the next query, undo back to the
previous one, finish a session whose answers equal the core run's, and survive a learner
restart. It prints the median time from the learner publishing a query to the page drawing it
and saves a screenshot under ``test-artifacts/``.
"""

from __future__ import annotations

import functools
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
import json
import queue
import threading
import time
from typing import Any, Callable

from chromium import ARTIFACTS, browser_context, require
from conftest import DOMAIN_ID
import numpy as np
from pref_learning_ros.display.scene import COLOURS
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig
from pref_learning_ros.nodes.console_node import ConsoleNode
from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

SCEN = load_scenario('mobile-s')
ITERATIONS = 10
TIMEOUT_MS = 20000


class Spinner:
    """Spin an executor in a thread; node changes run in that thread too (``call``)."""

    def __init__(self, context: Any) -> None:
        self.executor = SingleThreadedExecutor(context=context)
        self.context = context
        self.nodes: list = []
        self._jobs: queue.Queue = queue.Queue()
        self._stop = False
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop:
            while not self._jobs.empty():
                fn, box = self._jobs.get()
                try:
                    box.put((True, fn()))
                except Exception as exc:        # handed back to the caller
                    box.put((False, exc))
            self.executor.spin_once(timeout_sec=0.005)

    def call(self, fn: Callable[[], Any]) -> Any:
        box: queue.Queue = queue.Queue()
        self._jobs.put((fn, box))
        ok, value = box.get(timeout=60)
        if not ok:
            raise value
        return value

    def add(self, factory: Callable[..., Any], **kw: Any) -> Any:
        def make():
            node = factory(context=self.context, **kw)
            self.executor.add_node(node)
            self.nodes.append(node)
            return node
        return self.call(make)

    def remove(self, node: Any) -> None:
        def drop():
            self.executor.remove_node(node)
            self.nodes.remove(node)
            node.destroy_node()
        self.call(drop)

    def close(self) -> None:
        for node in list(self.nodes):
            self.remove(node)
        self._stop = True
        self._thread.join(timeout=10)
        self.executor.shutdown()


def _p(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


@pytest.fixture
def nodes():
    require()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    sp = Spinner(ctx)
    try:
        sp.add(PlannerNode, parameter_overrides=_p(start_goal_pair=0))
        learner = sp.add(LearnerNode, parameter_overrides=_p(seed=0, run=0,
                                                             max_iterations=ITERATIONS))
        console = sp.add(ConsoleNode, parameter_overrides=_p(port=0))
        yield sp, learner, console
    finally:
        sp.close()
        rclpy.try_shutdown(context=ctx)


def _wait_query(page, qid: Any) -> None:
    page.wait_for_selector(f'body[data-query="{qid}"]', timeout=TIMEOUT_MS)


def _wait_true(page, expression: str) -> None:
    """
    Poll ``expression`` in the page until it is true (or fail after the timeout).

    Playwright's ``wait_for_function`` evaluates its predicate with ``eval``, which the page's
    Content-Security-Policy (``script-src 'self'``) rightly forbids; ``evaluate`` is not bound by
    it.
    """
    end = time.monotonic() + TIMEOUT_MS / 1000
    while not page.evaluate(expression):
        assert time.monotonic() < end, f'timed out waiting for {expression}'
        time.sleep(0.02)


def _paths(page) -> dict[str, tuple[str, str]]:
    """Return each drawn path's stroke colour and points, by its data-path key."""
    return page.eval_on_selector_all(
        'svg#map polyline[data-path]',
        'els => Object.fromEntries(els.map(e => [e.dataset.path, '
        '[e.getAttribute("stroke"), e.getAttribute("points")]]))')


def test_console_session_in_chromium(nodes):
    sp, learner, console = nodes
    core = run_once(SCEN, SimulationConfig(seed=0, iterations=ITERATIONS), 0)['answers']
    ARTIFACTS.mkdir(exist_ok=True)
    with browser_context() as ctx:
        page = ctx.new_page()
        errors: list[str] = []
        page.on('pageerror', lambda e: errors.append(f'{e} {e.stack}'))
        page.goto(console.url)
        _wait_query(page, 1)
        drawn = _paths(page)
        assert drawn['A'][0] == COLOURS['A'] and drawn['B'][0] == COLOURS['B']
        assert drawn['A'][1] and drawn['B'][1] and drawn['A'][1] != drawn['B'][1]
        q1 = console.state.snapshot()[1]['query']
        hot = page.eval_on_selector_all('svg#map rect.zone.hot', 'els => els.map(e => '
                                        'e.dataset.zone)')
        assert sorted(hot) == sorted(q1['zones']) and hot
        assert page.inner_text('#wording') == q1['wording']
        assert page.inner_text('#progress') == f'question 1 of {ITERATIONS}'

        page.click('#btn-A')                                      # A, then the next query
        _wait_query(page, 2)
        assert page.inner_text('#progress') == f'question 2 of {ITERATIONS}'
        page.keyboard.press('Backspace')                          # never an undo
        page.click('#btn-undo')                                   # undo asks first,
        assert page.is_visible('#undo-confirm') and learner.session.iteration == 1
        page.click('#btn-undo-yes')                               # and back to query 1
        _wait_query(page, 1)
        assert _paths(page) == drawn and learner.session.iteration == 0

        for k, choice in enumerate(core):
            _wait_query(page, k + 1)
            if k % 2:
                page.keyboard.press(choice.lower())               # keys and buttons both
            else:
                page.click(f'#btn-{choice}')
        page.wait_for_selector('body[data-query="done"]', timeout=TIMEOUT_MS)
        _wait_true(page, f'document.querySelectorAll("#regret .regret-point").length '
                         f'>= {ITERATIONS}')
        got = ''.join('AB'[a.choice] for a in learner.session.learner.history)
        assert got == ''.join(core)
        assert console.sent == ['1 A', '1 undo'] + [f'{k + 1} {c}' for k, c in enumerate(core)]
        page.wait_for_selector('svg#map polyline[data-path="learned"]', timeout=TIMEOUT_MS)
        learned = console.state.snapshot()[1]['learned']
        final = SCEN.planner(0).optimal_path(learner.session.learner.estimate())
        assert learned['iteration'] == ITERATIONS
        assert np.allclose(learned['poses'], final.poses, atol=1e-3)
        page.screenshot(path=str(ARTIFACTS / 'console-mobile-s.png'))
        latencies = page.evaluate('window.consoleMetrics.latencies')

        sp.remove(learner)                                        # the learner restarts
        learner2 = sp.add(LearnerNode, parameter_overrides=_p(seed=0, run=0,
                                                              max_iterations=ITERATIONS))
        _wait_query(page, 1)
        assert _paths(page) == drawn
        page.keyboard.press('b')
        _wait_query(page, 2)
        assert [a.choice for a in learner2.session.learner.history] == [1]
        assert errors == []
    median = float(np.median(latencies))
    (ARTIFACTS / 'console-latency.json').write_text(json.dumps(
        {'latencies_ms': latencies, 'median_ms': median}, indent=1))
    print(f'\nconsole: publish -> drawn in the page, {len(latencies)} queries: median '
          f'{median:.1f} ms, max {max(latencies):.1f} ms (target median <= 200 ms)')
    assert len(latencies) == ITERATIONS + 1          # q2, q1 again (undo), then q2..q10


@pytest.fixture
def other_site(tmp_path):
    """Serve a page on another origin (another port) while the test runs."""
    (tmp_path / 'index.html').write_text('<p>another site</p>')
    handler = functools.partial(SimpleHTTPRequestHandler, directory=str(tmp_path))
    httpd = ThreadingHTTPServer(('127.0.0.1', 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f'http://127.0.0.1:{httpd.server_address[1]}/'
    httpd.shutdown()
    httpd.server_close()


POST = ('async ([url, kind]) => { try { const r = await fetch(url + "answer", {method: "POST",'
        ' mode: kind === "text/plain" ? "no-cors" : "cors", headers: {"Content-Type": kind}, '
        'body: JSON.stringify({query_id: 1, answer: "A"})}); return r.status; } '
        'catch (e) { return "blocked"; } }')


def test_console_refuses_a_page_of_another_origin(nodes, other_site):
    _, learner, console = nodes
    with browser_context() as ctx:
        page = ctx.new_page()
        page.goto(console.url)
        _wait_query(page, 1)
        other = ctx.new_page()
        other.goto(other_site)
        before = console.server.refused
        # a simple request is sent as is (the answer is opaque to the other page): refused
        assert other.evaluate(POST, [console.url, 'text/plain']) == 0
        # JSON needs a preflight (OPTIONS), which this console never grants
        assert other.evaluate(POST, [console.url, 'application/json']) == 'blocked'
        time.sleep(0.3)
        assert console.server.refused > before
        assert console.sent == [] and learner.session.iteration == 0
        assert page.inner_text('#progress') == f'question 1 of {ITERATIONS}'


def test_a_missing_chromium_fails_under_ci_and_skips_elsewhere(monkeypatch):
    import chromium
    monkeypatch.setattr(chromium, 'CHROMIUM', '/nonexistent/chromium')
    assert 'is missing' in chromium.missing()
    monkeypatch.setenv('CI', 'true')
    with pytest.raises(pytest.fail.Exception, match='CI needs the browser'):
        chromium.require()
    monkeypatch.delenv('CI')
    with pytest.raises(pytest.skip.Exception, match='is missing'):
        chromium.require()


def _served_query(sent: list, token: str = '', equal: bool = False):
    """Serve query 1 (ROS-free: the console's own view model and server)."""
    from pref_learning_ros.display.console_server import ConsoleServer, ConsoleState
    from pref_learning_ros.display.console_view import ConsoleView
    state = ConsoleState()
    view = ConsoleView(state, SCEN, 0)
    poses = np.array([[15.0, 15.0, 0.0], [45.0, 15.0, 0.0], [45.0, 45.0, 1.57]])
    view.on_path('A', poses, None, 1.0)
    view.on_path('B', poses[::-1], None, 1.0)
    view.on_summary({'query_id': 1, 'iteration': 0, 'max_iterations': 3, 'stamp': 1.0,
                     'A': {'time': 10.0}, 'B': {'time': 30.0}, 'equal_answers': equal})
    return ConsoleServer(state, sent.append, '127.0.0.1', 0, token=token).start()


def test_a_page_with_the_token_works_and_one_without_is_refused():
    require()
    sent: list = []
    server = _served_query(sent, token='t0ken')
    try:
        with browser_context() as ctx:
            page = ctx.new_page()
            page.goto(server.url.replace('t0ken', 'wrong'))
            assert 'needs its full link' in page.inner_text('body')   # a page, not JSON
            page.goto(server.url)
            _wait_query(page, 1)
            assert page.inner_text('#wording') == 'A takes 20 s less'
            assert not page.is_visible('#btn-same')
            page.keyboard.press('=')                      # no equal answers: ignored
            page.click('#btn-B')
            _wait_true(page, 'window.consoleMetrics.sent.length === 1')
    finally:
        server.stop()
    assert sent == ['1 B']


def test_about_the_same_is_offered_when_the_learner_takes_it():
    require()
    sent: list = []
    server = _served_query(sent, equal=True)
    try:
        with browser_context() as ctx:
            page = ctx.new_page()
            page.goto(server.url)
            _wait_query(page, 1)
            assert page.is_visible('#btn-same')
            page.keyboard.press('=')
            _wait_true(page, 'window.consoleMetrics.sent.length === 1')
    finally:
        server.stop()
    assert sent == ['1 same']


CONTRAST = """els => els.map(e => {
  const rgba = (s) => (s.match(/[\\d.]+/g) || []).map(Number);
  const lum = ([r, g, b]) => {
    const c = [r, g, b].map(v => { v /= 255; return v <= 0.04045 ? v / 12.92
                                                  : Math.pow((v + 0.055) / 1.055, 2.4); });
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
  };
  let bg = null;
  for (let n = e; n && !bg; n = n.parentElement) {
    const c = rgba(getComputedStyle(n).backgroundColor);
    if (c.length >= 3 && (c.length === 3 || c[3] > 0)) bg = c;
  }
  bg = bg || [255, 255, 255];
  const fg = rgba(getComputedStyle(e).color);
  const [hi, lo] = [lum(fg), lum(bg)].sort((a, b) => b - a);
  const r = e.getBoundingClientRect();
  return {id: e.id, ratio: (hi + 0.05) / (lo + 0.05), top: r.top, bottom: r.bottom,
          left: r.left, right: r.right, opacity: Number(getComputedStyle(e).opacity)};
})"""


def _real_query(equal: bool):
    """Serve query 3 of the core session (seed 0, run 0), as the learner asks it."""
    import importlib
    import sys
    sys.path.insert(0, str(ARTIFACTS.parent / 'scripts'))
    shots = importlib.import_module('console_screenshots')
    from pref_learning_ros.display.console_server import ConsoleServer, ConsoleState
    from pref_learning_ros.display.console_view import ConsoleView
    state = ConsoleState()
    view = ConsoleView(state, SCEN, 0)
    shots.feed(view, SCEN, 0, 3)
    view.on_status({'state': 'asking', 'iteration': 2, 'equal_answers': equal,
                    'max_iterations': 10})
    view.on_learner(True, '')
    return ConsoleServer(state, lambda text: None, '127.0.0.1', 0).start()


@pytest.mark.parametrize('size', [(390, 844), (1366, 768)], ids=['phone', 'laptop'])
def test_answer_buttons_are_on_screen_and_readable_at_phone_and_laptop_sizes(size):
    require()
    server = _real_query(equal=True)
    width, height = size
    try:
        with browser_context(width, height) as ctx:
            page = ctx.new_page()
            page.goto(server.url)
            _wait_query(page, 3)
            assert page.evaluate('window.scrollY') == 0
            buttons = page.eval_on_selector_all('#buttons button.answer', CONTRAST)
            texts = page.eval_on_selector_all('#progress, #wording, #keys, #regret-help, '
                                              '#connection, #btn-undo', CONTRAST)
            names = page.eval_on_selector_all(
                'svg#map text.zone-name', 'els => els.map(e => [e.textContent, '
                'e.getBoundingClientRect().height / e.children.length])')
            keys = page.inner_text('#keys')
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / f'console-{width}x{height}.png'))
    finally:
        server.stop()
    assert [b['id'] for b in buttons] == ['btn-A', 'btn-B', 'btn-same']
    for b in buttons:                       # whole, on screen, without a scroll
        assert 0 <= b['top'] < b['bottom'] <= height and 0 <= b['left'] < b['right'] <= width, b
        assert b['ratio'] >= 4.5 and b['opacity'] == 1, b
    for t in texts:
        assert t['ratio'] >= 4.5, t
    assert names and all(h >= 10 for _, h in names), names      # zone names readable
    assert all('_' not in text for text, _ in names), names      # display names, not ids
    for key in ('A', 'B', 'S', 'U'):
        assert key in keys.split()
    print(f'\n{width}x{height}: ' + ', '.join(
        f"{b['id']} y {b['top']:.0f}-{b['bottom']:.0f} contrast {b['ratio']:.2f}:1"
        for b in buttons) + '; texts ' + ', '.join(
        f"{t['id']} {t['ratio']:.2f}:1" for t in texts) +
        f'; zone names {min(h for _, h in names):.1f}-{max(h for _, h in names):.1f} px tall')


def test_a_console_out_of_reach_is_said_and_the_message_clears_on_reconnecting():
    # issue 22: "not sent: TypeError: Failed to fetch" stayed after reconnecting
    require()
    sent: list = []
    server = _served_query(sent)
    try:
        with browser_context() as ctx:
            page = ctx.new_page()
            page.goto(server.url)
            _wait_query(page, 1)
            ctx.set_offline(True)                      # the console cannot be reached
            page.click('#btn-A')
            _wait_true(page, 'document.getElementById("message").textContent'
                             '.includes("cannot be reached")')
            assert sent == []
            ctx.set_offline(False)                     # back: the event stream reconnects
            _wait_true(page, 'document.getElementById("message").textContent === '
                             '"Reconnected to the console."')
            page.click('#btn-A')
            _wait_true(page, 'window.consoleMetrics.sent.length === 1')
    finally:
        server.stop()
    assert sent == ['1 A']
