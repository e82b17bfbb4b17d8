"""
The learner killed mid-session: each operator client says so within a second.

Neither client takes an answer it cannot deliver, and each carries on by itself after the
learner restarts.

The learner runs as a process of its own (SIGKILL is a real kill) with default settings: no
``session`` is given, so it journals under the name it derives, in the state folder
(``$PREF_LEARNING_STATE``, here the test's own), and the restart resumes that. The planner and
the client (the browser console, or the terminal operator of ``user_proxy_node``) run in this
process. Each test prints how long its client
took to say that the learner was gone.
"""

from __future__ import annotations

import io
import os
import subprocess
import sys
import time

from chromium import browser_context, require
from conftest import DOMAIN_ID
from pref_learning_ros.nodes.console_node import ConsoleNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from pref_learning_ros.nodes.process_runner import node_env
from pref_learning_ros.nodes.user_proxy_node import UserProxyNode
import pytest
from rclpy.parameter import Parameter
from test_console_browser import Spinner

GONE_WITHIN_S = 1.0
TIMEOUT_S = 60.0


def _p(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


class LearnerProcess:
    """``learner_node`` as a process with default journaling; kill and restart it."""

    def __init__(self, folder, logs, iterations: int = 6) -> None:
        self.params = {'scenario': 'mobile-s', 'seed': 0, 'run': 0,
                       'max_iterations': iterations}
        self.folder, self.logs, self.n, self.proc = folder, logs, 0, None
        self.start()

    def start(self) -> None:
        self.n += 1
        cmd = [sys.executable, '-m', 'pref_learning_ros.nodes.learner_node', '--ros-args',
               '--log-level', 'warn'] + [a for k, v in self.params.items()
                                         for a in ('-p', f'{k}:={v}')]
        with open(self.logs / f'learner-{self.n}.log', 'w') as out:
            env = dict(node_env(DOMAIN_ID), PREF_LEARNING_STATE=str(self.folder))
            self.proc = subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT)

    def kill(self) -> tuple[float, float]:
        """SIGKILL the learner; return the moment it was killed (monotonic, wall clock)."""
        t0, wall = time.monotonic(), time.time()
        self.proc.kill()
        self.proc.wait()
        return t0, wall

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def _until(done, timeout: float = TIMEOUT_S, what: str = '') -> None:
    end = time.monotonic() + timeout
    while not done():
        assert time.monotonic() < end, f'timed out waiting for {what or done}'
        time.sleep(0.01)


@pytest.fixture
def session(tmp_path):
    """Planner in this process, the learner as a process; the spinner adds the client."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    sp = Spinner(ctx)
    learner = None
    try:
        sp.add(PlannerNode, parameter_overrides=_p(start_goal_pair=0))
        learner = LearnerProcess(tmp_path / 'journals', tmp_path)
        yield sp, learner
    finally:
        if learner is not None:
            learner.stop()
        sp.close()
        rclpy.try_shutdown(context=ctx)


def _answers(console) -> str:
    return str((console.state.snapshot()[1].get('status') or {}).get('answers', ''))


def test_the_page_says_the_learner_is_gone_and_resumes_after_a_restart(session):
    require()
    sp, learner = session
    console = sp.add(ConsoleNode, parameter_overrides=_p(port=0))
    with browser_context(390, 844) as ctx:
        page = ctx.new_page()
        errors: list[str] = []
        page.on('pageerror', lambda e: errors.append(str(e)))
        page.goto(console.url)
        for qid, word in [(1, 'A'), (2, 'B')]:
            page.wait_for_selector(f'body[data-query="{qid}"]', timeout=TIMEOUT_S * 1000)
            page.click(f'#btn-{word}')
            _until(lambda: page.inner_text('#message').startswith('Taken'), what='taken')
        page.wait_for_selector('body[data-query="3"]', timeout=TIMEOUT_S * 1000)
        assert _answers(console) == 'AB'
        assert page.get_attribute('body', 'data-learner') == 'alive'

        t0, wall = learner.kill()
        page.wait_for_selector('body[data-learner="gone"]', timeout=TIMEOUT_S * 1000)
        node_s = console.watch.since - t0
        # when the page showed it (its own clock, the same wall clock as this process)
        took = page.evaluate('window.consoleMetrics.learner.filter(e => e[0] === "gone")'
                             '.pop()[1]') / 1000 - wall
        banner = page.inner_text('#gone')
        assert 'stopped' in banner and 'not taken' in banner
        sent = list(console.sent)
        page.click('#btn-A')                                 # refused, with a message
        assert page.inner_text('#message').startswith('Not sent: the learner has stopped')
        assert console.sent == sent

        learner.start()                                      # default settings again
        page.wait_for_selector('body[data-learner="alive"]', timeout=TIMEOUT_S * 1000)
        _until(lambda: _answers(console) == 'AB' and page.get_attribute(
            'body', 'data-query') == '3', what='query 3 asked again')
        status = console.state.snapshot()[1]['status']
        assert (status.get('replayed'), status.get('lost')) == (2, 0), status  # and says so
        assert page.inner_text('#gone') == '' and not page.is_visible('#gone')
        page.click('#btn-B')
        page.wait_for_selector('body[data-query="4"]', timeout=TIMEOUT_S * 1000)
        _until(lambda: _answers(console) == 'ABB', what='ABB')
        assert errors == []
    print(f'\nconsole: the learner gone, shown {took * 1000:.0f} ms after SIGKILL (the node '
          f'knew after {node_s * 1000:.0f} ms; target {GONE_WITHIN_S * 1000:.0f} ms)')
    assert took <= GONE_WITHIN_S


def test_the_terminal_says_the_learner_is_gone_and_resumes_after_a_restart(session):
    sp, learner = session
    r, w = os.pipe()
    keys, typed = os.fdopen(r, 'r'), os.fdopen(w, 'w')
    screen = io.StringIO()
    user = sp.add(UserProxyNode, input_stream=keys, output_stream=screen,
                  parameter_overrides=_p(mode='operator'))

    def type_line(line: str) -> None:
        typed.write(line + '\n')
        typed.flush()

    def seen(text: str, count: int = 1) -> bool:
        return screen.getvalue().count(text) >= count

    try:
        for qid, word in [(1, 'a'), (2, 'b')]:
            _until(lambda: seen(f'=== query {qid} ==='), what=f'query {qid}')
            type_line(word)
            _until(lambda: seen(f"the learner took '{qid} {word.upper()}'"), what='taken')
        _until(lambda: seen('=== query 3 ==='), what='query 3')
        assert user._seen.snapshot()[1]['status'].get('answers') == 'AB'

        t0, _ = learner.kill()
        _until(lambda: seen('!!! the learner has stopped'), what='gone')
        took = time.monotonic() - t0
        type_line('a')                                       # refused, with a message
        _until(lambda: seen('not sent: the learner has stopped'), what='refusal')
        learner.start()
        _until(lambda: seen('the learner is back'), what='back')
        _until(lambda: seen('=== query 3 ===', 2), what='query 3 asked again')
        status = user._seen.snapshot()[1]['status']
        assert (status.get('replayed'), status.get('lost')) == (2, 0), status  # and says so
        type_line('b')
        _until(lambda: seen("the learner took '3 B'"), what='3 B taken')
        assert user._seen.snapshot()[1]['status'].get('answers') == 'ABB'
        assert screen.getvalue().count('=== query 1 ===') == 1      # each printed once
    finally:
        typed.close()
        keys.close()
    print(f'\nterminal: the learner gone, said {took * 1000:.0f} ms after SIGKILL '
          f'(target {GONE_WITHIN_S * 1000:.0f} ms)')
    assert took <= GONE_WITHIN_S
