"""
The terminal operator: each query printed once, undo by id, ``same`` as the learner says.

An undo names the answer it undoes and the query asked again is printed again.
"""

import io
import os

from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from pref_learning_ros.nodes.user_proxy_node import UserProxyNode
from probe import Probe
from rclpy.parameter import Parameter
from std_msgs.msg import String


def _p(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


def test_each_query_once_undo_by_id_and_the_reasked_query_shown(graph):
    probe = graph.add(Probe, topics={'query/answer': String})
    graph.add(PlannerNode)
    learner = graph.add(LearnerNode, parameter_overrides=_p(max_iterations=4))
    r, w = os.pipe()
    keys, typed = os.fdopen(r, 'r'), os.fdopen(w, 'w')
    screen = io.StringIO()
    graph.add(UserProxyNode, input_stream=keys, output_stream=screen,
              parameter_overrides=_p(mode='operator'))

    def type_and_wait(line, done, timeout=20.0):
        typed.write(line + '\n')
        typed.flush()
        assert graph.spin_until(done, timeout=timeout), (line, screen.getvalue()[-600:])

    def count(text):
        return screen.getvalue().count(text)

    try:
        assert graph.spin_until(lambda: count('=== query 1 ===') == 1, timeout=30)
        graph.spin_for(2.0)                       # the map comes too: no second print
        assert count('=== query 1 ===') == 1 and 'path A' in screen.getvalue()
        type_and_wait('b', lambda: count("the learner took '1 B'") and count('=== query 2 ==='))
        # issue 22: '6 undo' went out bare and undid another answer; now an undo names the
        # last answer and is refused here for any other
        type_and_wait('2 undo', lambda: count('cannot undo query 2'))
        type_and_wait('undo', lambda: count("the learner took '1 undo'"))
        # the learner asks query 1 again: the terminal shows it (it used to ignore the id)
        assert graph.spin_until(lambda: count('=== query 1 ===') == 2, timeout=20)
        assert learner.session.iteration == 0
        type_and_wait('a', lambda: count("the learner took '1 A'"))
        assert [m.data for m in probe.got['query/answer']] == ['1 B', '1 undo', '1 A']
        assert [a.choice for a in learner.session.learner.history] == [0]
        assert count('=== query 2 ===') == 2              # asked twice, printed twice
    finally:
        typed.close()
        keys.close()


def test_same_is_taken_when_the_learner_says_so_and_refused_when_it_says_not(graph):
    from msg_adapters import query_summary
    import numpy as np
    from pref_learning_ros.environments import load_scenario
    scen = load_scenario('mobile-s')
    probe = graph.add(Probe, topics={})
    r, w = os.pipe()
    keys = os.fdopen(r, 'r')
    screen = io.StringIO()
    user = graph.add(UserProxyNode, input_stream=keys, output_stream=screen,
                     parameter_overrides=_p(mode='operator'))
    f = np.zeros(scen.dim)
    msg = query_summary(1, 0, 3, scen.feature_names, f, f)
    user.on_summary(msg)
    pub = probe.publisher('query/answer', String)
    assert pub is not None
    for says, line, want in [(False, 'same', 'does not take "about the same"'),
                             (True, 'same', None)]:
        user._seen.update(status={'equal_answers': says, 'instance': 'x', 'accepted': 0})
        if want:
            try:
                user._key(line)
            except ValueError as exc:
                assert want in str(exc)
            else:
                raise AssertionError('same was sent to a learner that does not take it')
        else:
            user._deliver = lambda text: screen.write(f'SENT {text}\n')
            user._key(line)
            assert 'SENT 1 same' in screen.getvalue()
    os.close(w)
    keys.close()
