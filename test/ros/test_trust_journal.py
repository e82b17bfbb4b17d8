"""Durable by default, one writer, trust that recovers, forged ends, exact undo, equal answers."""

import io
import os
import subprocess
import sys

import msg_adapters as ma
import numpy as np
from pref_learning_ros.core.journal import (default_folder, Journal, journal_path, JournalBusy,
                                            mark_path)
from pref_learning_ros.core.methods import DEFAULT_METHOD
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig
from pref_learning_ros.nodes.learner_journal import derived_name
from pref_learning_ros.nodes.planner_node import PlannerNode
from pref_learning_ros.nodes.user_proxy_node import UserProxyNode
from probe import Probe, query_status as status
import pytest
from rclpy.node import Node
from std_msgs.msg import String
from test_reliability import _p, learner, TOPICS  # the same learner set-up
import yaml

SCEN = load_scenario('mobile-s')
NAMES = SCEN.feature_names


def _session(graph, probe, n, **kw):
    """Start planner, learner and simulated user; return them once ``n`` answers are in."""
    graph.add(PlannerNode)
    node = learner(graph, **kw)
    user = graph.add(UserProxyNode, parameter_overrides=_p(answer_delay=0.05))
    assert graph.spin_until(lambda: node.session is not None and node.session.iteration >= n,
                            timeout=30)
    return node, user


def test_a_learner_with_default_settings_journals_and_a_restart_says_what_it_replayed(graph):
    probe = graph.add(Probe, topics=TOPICS)
    node, user = _session(graph, probe, 3, max_iterations=8)
    graph.remove(user)
    name = node.cfg['session']
    assert name.startswith('mobile-s-s0-r0-') and name == status(probe)['session']
    assert journal_path(default_folder(), name).exists()
    answers = ''.join('AB='[a.choice] for a in node.session.learner.history)
    graph.remove(node)                                     # killed: restart as the docs say
    again = learner(graph, max_iterations=8)
    assert graph.spin_until(lambda: again.session is not None, timeout=20)
    assert ''.join('AB='[a.choice] for a in again.session.learner.history) == answers
    assert graph.spin_until(lambda: status(probe).get('replayed') == len(answers))
    st = status(probe)
    assert st['lost'] == 0 and f'{len(answers)} journaled answers replayed, 0 lost' in st['last']


def test_the_derived_name_follows_the_set_up_and_fits_a_session_name():
    ident = {'scenario': 'x' * 80, 'seed': 2**31 - 1, 'run': 7, 'method': 'bayes-regret-ratio',
             'p': 0.85}
    name = derived_name(ident)
    journal_path('/tmp', name)                           # a valid session name
    assert name == derived_name(dict(ident)) and name != derived_name({**ident, 'p': 0.9})
    assert name != derived_name({**ident, 'run': 8}) and len(name) <= 64
    assert name == derived_name(ident, '/learner') != derived_name(ident, '/robot2/learner')


def test_session_empty_keeps_no_journal_and_says_so(graph):
    probe = graph.add(Probe, topics=TOPICS)
    node = learner(graph, session='')
    assert node.journal is None
    assert graph.spin_until(lambda: status(probe).get('journal') == 'off')
    assert status(probe)['session'] == '' and not os.listdir(default_folder())


def test_a_second_learner_on_the_same_session_refuses_to_start(graph, tmp_path):
    first = learner(graph, session='shared', journal_folder=str(tmp_path))
    with pytest.raises(JournalBusy, match=f'in use by another learner \\(pid {os.getpid()}\\)'):
        learner(graph, session='shared', journal_folder=str(tmp_path))
    graph.remove(first)                                    # the first one stops: free again
    learner(graph, session='shared', journal_folder=str(tmp_path))


def test_a_finished_derived_session_is_kept_aside_and_a_new_one_starts(graph):
    probe = graph.add(Probe, topics=TOPICS)
    node, user = _session(graph, probe, 2, max_iterations=2)
    name = node.cfg['session']
    graph.remove(node)
    again = learner(graph, max_iterations=2)
    assert again.journal.answers == [] and again.cfg['session'] == name
    kept = [f for f in os.listdir(default_folder()) if f.startswith(name + '.2')]
    assert len(kept) == 2 and {f.split('.')[-1] for f in kept} == {'journal', 'ack'}


def test_a_damaged_journal_stops_the_learner_with_exit_9_and_one_line(tmp_path):
    path = journal_path(tmp_path, 'bad')
    lines = _journal_of_learner(path)
    path.write_bytes(b'\n'.join(lines[:-2] + [lines[-2][:-3] + b'}}}', b'']))   # garbled
    out = subprocess.run([sys.executable, '-m', 'pref_learning_ros.nodes.learner_node',
                          '--ros-args', '-p', 'session:=bad', '-p',
                          f'journal_folder:={tmp_path}'], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 9, out.stderr
    err = [t for t in out.stderr.splitlines() if 'error' in t]
    assert len(err) == 1 and 'line 3 is not a JSON record' in err[0] and '1 lost' in err[0]


def _journal_of_learner(path):
    """Write the journal a learner with default settings would hold after two answers."""
    from pref_learning_ros.core.journal import digest, Entry, identity
    from pref_learning_ros.experiments.simulation import run_streams
    w = SCEN.weight_space.sample(run_streams(0, 0).bank, SCEN.bank_size)
    ident = identity(scenario=SCEN.name, features=list(NAMES), seed=0, run=0,
                     bank_size=SCEN.bank_size, p=SCEN.p, method=DEFAULT_METHOD,
                     form='excess', weights=digest(w))
    j = Journal.open(path, ident)
    for k in (1, 2):
        j.append(Entry('answer', k, 0, 0, 1, 'a', 'b'))
    j.close()
    assert mark_path(path).exists()
    return path.read_bytes().split(b'\n')


def test_an_empty_entry_in_a_trust_list_is_an_error_at_start(graph):
    with pytest.raises(ValueError, match='trusted_planners: an empty entry'):
        learner(graph, trusted_planners=[''])
    with pytest.raises(ValueError, match='trusted_learners: an empty entry'):
        graph.add(UserProxyNode, parameter_overrides=_p(trusted_learners=['/learner', ' ']))


class _Intruder(Node):
    def __init__(self, topic, **kw):
        super().__init__('intruder', **kw)
        self.pub = self.create_publisher(String, topic, 10)


def test_an_answer_refused_while_an_intruder_is_on_the_topic_is_asked_again_after(graph):
    probe = graph.add(Probe, topics=TOPICS)
    graph.add(PlannerNode)
    node = learner(graph, trusted_answer_sources=['/user_proxy'], session='')
    intruder = graph.add(_Intruder, topic='query/answer')
    graph.add(UserProxyNode)
    assert graph.spin_until(lambda: node.rejected >= 1, timeout=30)   # the proxy's answer
    graph.spin_for(0.5)
    assert node.session.iteration == 0
    graph.remove(intruder)
    assert graph.spin_until(lambda: node.session.iteration >= 2, timeout=15)
    assert graph.spin_until(lambda: status(probe).get('accepted', 0) >= 2)


def test_a_proxy_that_refused_a_summary_answers_once_the_forger_is_gone(graph):
    graph.add(Probe, topics=TOPICS)
    graph.add(PlannerNode)
    forger = graph.add(_Intruder, topic='query/summary')
    node = learner(graph, session='')
    user = graph.add(UserProxyNode, parameter_overrides=_p(trusted_learners=['/learner']))
    assert graph.spin_until(lambda: node.session is not None and user.rejected >= 1,
                            timeout=30)
    graph.spin_for(0.5)
    assert node.session.iteration == 0 and not user.answered
    graph.remove(forger)
    assert graph.spin_until(lambda: node.session.iteration >= 2, timeout=15)


def _operator(graph):
    r, w = os.pipe()
    keys, screen = os.fdopen(r, 'r'), io.StringIO()
    user = graph.add(UserProxyNode, input_stream=keys, output_stream=screen,
                     parameter_overrides=_p(mode='operator'))
    return user, screen, w, keys


def _status(**kw):
    return String(data=yaml.safe_dump({'state': 'asking', 'stamp': 100.0, **kw}))


def test_a_forged_done_does_not_end_an_operators_session(graph):
    user, screen, w, keys = _operator(graph)
    f = np.ones((2, len(NAMES)))
    user.on_status(_status(query_id=3, stamp=99.0, instance='abc'))
    user.on_summary(ma.query_summary(3, 2, 10, NAMES, f[0], f[1]))
    user.on_summary(String(data='{query_id: null, state: done}'))          # forged
    assert user._pending == 3 and 'session finished' not in screen.getvalue()
    user.on_status(_status(query_id=3, stamp=101.0, instance='abc'))        # the heartbeat
    assert user.rejected == 1 and user._pending == 3 and user.end.held is None   # still open
    done = {'query_id': None, 'state': 'done', 'reason': 'budget', 'stamp': 102.0,
            'instance': 'abc'}
    user.on_summary(String(data=yaml.safe_dump(done)))     # the learner's own done ...
    assert 'session finished' not in screen.getvalue()
    user.on_status(_status(state='done', query_id=None, stamp=102.1, instance='abc'))
    assert 'session finished: budget' in screen.getvalue()                  # ... confirmed
    os.close(w)
    user._reader.join(timeout=5)
    keys.close()


def test_a_done_whose_status_came_first_ends_at_once_and_a_stale_status_refutes_nothing(graph):
    user, screen, w, keys = _operator(graph)
    f = np.ones((2, len(NAMES)))
    user.on_summary(ma.query_summary(4, 3, 10, NAMES, f[0], f[1]))
    done = {'query_id': None, 'state': 'done', 'reason': 'budget', 'stamp': 50.0}
    user.on_summary(String(data=yaml.safe_dump(done)))
    user.on_status(_status(query_id=4, stamp=49.0))          # older than the done: no verdict
    assert user.rejected == 0 and user.end.held is not None
    user.on_status(_status(state='done', query_id=None, stamp=50.1))
    assert 'session finished' in screen.getvalue() and user._pending is None
    os.close(w)
    user._reader.join(timeout=5)
    keys.close()


def test_undo_names_the_last_answer_and_is_journaled_with_its_id(graph, tmp_path):
    probe = graph.add(Probe, topics=TOPICS)
    graph.add(PlannerNode)
    node = learner(graph, session='u', journal_folder=str(tmp_path))
    assert graph.spin_until(lambda: node.session is not None, timeout=20)
    for k in (1, 2):
        assert node.take_answer(k, 0, 'test').accepted
    out = node.take_answer(1, None, 'test')                   # '1 undo': not the last answer
    assert not out.accepted and 'the last answered is 2' in out.reason
    assert node.session.iteration == 2 and len(node.journal.entries) == 2
    assert node.take_answer(2, None, 'test').accepted           # '2 undo'
    assert node.session.iteration == 1 and node.session.current.id == 2
    undo = node.journal.entries[-1]
    assert (undo.kind, undo.query_id) == ('undo', 2)
    assert graph.spin_until(lambda: status(probe).get('ack') == '2:undo')


def test_the_learner_says_it_takes_equal_answers_and_the_simulated_user_gives_them(graph):
    probe = graph.add(Probe, topics=TOPICS)
    graph.add(PlannerNode)
    node = learner(graph, max_iterations=10, session='', run=3)
    graph.add(UserProxyNode, parameter_overrides=_p(indifference=5.0, run=3))   # the study's δ
    assert graph.spin_until(lambda: node.session is not None and node.session.done, timeout=40)
    assert graph.spin_until(lambda: status(probe).get('state') == 'done')
    assert status(probe)['equal_answers'] is True
    summaries = [yaml.safe_load(m.data) for m in probe.got['query/summary']]
    assert all(d['equal_answers'] is True for d in summaries if d.get('query_id') is not None)
    rec = run_once(SCEN, SimulationConfig(seed=0, iterations=10, method=DEFAULT_METHOD), 3,
                   derived=True, indifference=5.0)
    want = ''.join(rec['answers'])
    assert status(probe)['answers'] == want and '=' in want          # the core run, equal too
    assert [m.data.split(':')[1] for m in probe.got['query/answer']].count('same') == \
        want.count('=')


def test_a_user_with_delta_answers_a_or_b_to_a_learner_that_takes_no_equal_answers():
    from pref_learning_ros.core.derived_answers import derived_choice
    from pref_learning_ros.core.users import make_choice_model, SimulatedUser
    w = np.ones(3)
    user = SimulatedUser(w, SCEN.sense, make_choice_model('logistic'), None, indifference=5.0)
    fa, fb = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.5])       # |Δu| = 0.5 < δ
    assert derived_choice(user, 0, 0, 1, fa, fb) == 2
    assert derived_choice(user, 0, 0, 1, fa, fb, equal=False) in (0, 1)
    user0 = SimulatedUser(w, SCEN.sense, make_choice_model('logistic'), None)
    assert derived_choice(user, 0, 0, 1, fa, fb, equal=False) == derived_choice(user0, 0, 0, 1,
                                                                                fa, fb)
