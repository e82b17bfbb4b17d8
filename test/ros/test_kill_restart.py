"""
SIGKILL the learner (and, half the time, the simulated proxy) at 10 random points; restart.

Three separate processes started like ``nodes/demo.py`` starts them, on the test's private
domain. The learner journals every answer before acknowledging it (``session`` parameter), the
proxy derives each answer from the query's content: whatever the kill point (during the build,
idle with a query open, an answer in flight) the session ends equal to the uninterrupted core
run (``run_once(..., derived=True)``) and every acknowledged answer survives.
"""

import subprocess
import sys

from conftest import DOMAIN_ID
from journal_helpers import identity_of
import numpy as np
from pref_learning_ros.core.journal import Journal, journal_path
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig
from pref_learning_ros.nodes.process_runner import node_env, NodeProcesses
from probe import Probe
from std_msgs.msg import String
import yaml

SCEN = load_scenario('mobile-s')
SEED, RUN, ITERATIONS = 4, 4, 20
PHASES = ('build', 'idle', 'in flight')
DELAY = 0.6                 # the simulated user's thinking time, s


class Session:
    """The three node processes, a probe on the graph, and kill/restart helpers."""

    def __init__(self, graph, folder, logs):
        self.graph, self.logs, self.n, self.docs = graph, logs, 0, []
        self.env = node_env(DOMAIN_ID)
        self.common = {'scenario': 'mobile-s', 'seed': SEED, 'run': RUN}
        self.learner_params = {**self.common, 'max_iterations': ITERATIONS, 'session': 'kill',
                               'journal_folder': str(folder), 'request_block': 1,
                               'request_window': 1, 'heartbeat_period': 0.1}
        self.probe = graph.add(Probe, topics={'query/status': String, 'query/answer': String})
        self.planner = self.spawn('planner_node', {'scenario': 'mobile-s',
                                                   'start_goal_pair': RUN % 3})
        self.learner = self.spawn('learner_node', self.learner_params)
        self.proxy = self.spawn('user_proxy_node', {**self.common, 'answer_delay': DELAY})

    def spawn(self, node, params):
        """Start ``python -m pref_learning_ros.nodes.<node>`` as demo.py does, logs to a file."""
        self.n += 1
        cmd = [sys.executable, '-m', f'pref_learning_ros.nodes.{node}', '--ros-args',
               '--log-level', 'warn']
        for k, v in params.items():
            cmd += ['-p', f'{k}:={v}']
        with open(self.logs / f'{self.n:02d}-{node}.log', 'w') as out:
            return subprocess.Popen(cmd, env=self.env, stdout=out, stderr=subprocess.STDOUT)

    def statuses(self, since=0, instance=None):
        """Status documents from index ``since`` on, of learners other than ``instance``."""
        got = self.probe.got['query/status']
        self.docs += [yaml.safe_load(m.data) for m in got[len(self.docs):]]   # parse once
        return [d for d in self.docs[since:] if d.get('instance') != instance]

    def wait(self, done, timeout=60.0):
        assert self.graph.spin_until(done, timeout=timeout), 'timed out'

    def kill_and_restart(self, with_proxy):
        self.learner.kill()
        self.learner.wait()
        if with_proxy:
            self.proxy.kill()
            self.proxy.wait()
        mark = len(self.probe.got['query/status'])
        self.learner = self.spawn('learner_node', self.learner_params)
        if with_proxy:
            self.proxy = self.spawn('user_proxy_node', {**self.common, 'answer_delay': DELAY})
        return mark

    def stop(self):
        nodes = NodeProcesses(self.env)            # the demo's runner stops them the same way
        nodes.procs = [self.learner, self.proxy, self.planner]
        return nodes.stop()


def _reach(s, phase, mark, gone, rng):
    """
    Spin until the learner started after ``mark`` is in ``phase``; return the phase reached.

    A build can be over before the probe discovers the new learner (then only its latched
    ``asking`` status arrives): such a kill is counted as the phase it really hit.
    """
    def new():
        return s.statuses(mark, instance=gone)

    s.wait(lambda: bool(new()))
    if phase == 'build':
        if new()[0]['state'] in ('building', 'waiting'):
            s.graph.spin_for(rng.uniform(0.0, 0.2))
            if new()[-1]['state'] in ('building', 'waiting'):
                return 'build'
        phase = 'idle'
    s.wait(lambda: new()[-1]['state'] in ('asking', 'done'))
    if phase == 'idle':
        s.graph.spin_for(rng.uniform(0.0, 0.5 * DELAY))  # the proxy is still thinking
        return 'idle'
    seen = len(s.probe.got['query/answer'])
    s.wait(lambda: len(s.probe.got['query/answer']) > seen or new()[-1]['state'] == 'done')
    return 'in flight'                                    # kill as the answer travels


def _tails(folder):
    """Return the last lines of every node log, for a failure message."""
    out = []
    for log in sorted(folder.glob('*.log')):
        out.append(f'== {log.name}\n' + ''.join(log.read_text().splitlines(True)[-8:]))
    return '\n'.join(out)


def test_sigkill_at_10_random_points_loses_nothing(graph, tmp_path):
    rng = np.random.default_rng(2026)
    want = ''.join(run_once(SCEN, SimulationConfig(seed=SEED, iterations=ITERATIONS), RUN,
                            derived=True)['answers'])
    with_proxy = set(rng.choice(10, size=5, replace=False).tolist())
    s = Session(graph, tmp_path, tmp_path)
    mark, gone, killed_at = 0, None, []
    try:
        for k in range(10):
            phase = PHASES[k % 3] if k < 9 else PHASES[int(rng.integers(3))]
            hit = _reach(s, phase, mark, gone, rng)
            last = s.statuses(mark, instance=gone)[-1]
            if last['state'] == 'done':
                break
            killed_at.append((hit, last['state'], last['iteration']))
            gone = last['instance']                       # the learner about to die
            mark = s.kill_and_restart(k in with_proxy)
        s.wait(lambda: any(st['state'] == 'done' for st in s.statuses(mark, gone)), timeout=120)
    except AssertionError:
        print(f'kills so far {killed_at}\n{_tails(tmp_path)}')
        raise
    finally:
        codes = s.stop()
    print(f'kill points (phase, learner state, iteration): {killed_at}; proxy killed too '
          f'at kills {sorted(with_proxy)}')
    assert len(killed_at) == 10, killed_at
    assert {p for p, _, _ in killed_at} >= {'idle', 'in flight'}
    assert sum(p == 'build' for p, _, _ in killed_at) >= 1, killed_at
    final = [st for st in s.statuses(mark, gone) if st['state'] == 'done'][-1]
    assert final['answers'] == want, (final, killed_at)
    # zero lost: every answer any learner acknowledged is in the final history, in its place
    for st in s.statuses():
        ack = st.get('ack')
        if ack and not ack.endswith('undo'):
            qid, letter = ack.split(':')
            assert want[int(qid) - 1] == letter, (ack, want)
    journal = Journal.open(journal_path(tmp_path, 'kill'), _identity(tmp_path))
    assert ''.join('AB'[e.choice] for e in journal.answers) == want
    assert codes[2] == 0                                  # the planner never died


def _identity(folder):
    """Return the journal's own identity, to read it back the way the learner does."""
    return identity_of(journal_path(folder, 'kill'))
