"""Answer floods from another process: every real answer is kept, the junk is counted."""

import os
import subprocess
import sys
import time

from pref_learning_ros.nodes.common import LATCHED
from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from pref_learning_ros.nodes.user_proxy_node import UserProxyNode
from probe import Probe, query_status as status
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray, String

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def test_a_flood_of_junk_keeps_every_real_answer_or_says_what_was_lost(graph, junk=4998):
    """
    1-2 of 3 real answers were lost among 1,000-5,000 junk ones, ``dropped`` still 0.

    Measured here before: 0 of 3 real answers taken among 4,998 junk ones (1,002 read).
    """
    graph.add(PlannerNode)
    learner = graph.add(LearnerNode, parameter_overrides=[
        Parameter('heartbeat_period', value=0.2)])
    probe = graph.add(Probe, topics={'query/status': String})
    assert graph.spin_until(lambda: learner.session is not None, timeout=30)
    flood = subprocess.Popen([sys.executable, os.path.join(HERE, 'flood_answers.py'),
                              str(junk), '1', '3'], env=dict(os.environ, PYTHONPATH=ROOT),
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert flood.stdout.readline().strip() == 'published'
        assert graph.spin_until(lambda: learner.session.iteration == 3, timeout=60), (
            learner.rejected, learner.dropped, learner.session.iteration)
        graph.spin_for(1.0)
    finally:
        flood.stdin.close()
        flood.wait(timeout=30)
    # the junk writer (KEEP_LAST 100) may drop its own unsent junk: the middleware reports
    # that as lost, and the learner says how many on its status (``dropped``)
    assert graph.spin_until(lambda: status(probe).get('rejected') == learner.rejected > 0
                            and status(probe).get('dropped') == learner.dropped)
    st = status(probe)
    assert st['answers'] == 'BBB' and st['accepted'] == 3
    assert st['rejected'] + st['dropped'] >= junk * 0.9      # junk read or said lost


def test_a_flood_of_malformed_features_at_the_simulated_user_does_not_stall_the_session(graph):
    """16,540 malformed query/features left the session stalled after the flood had ended."""
    graph.add(PlannerNode)
    learner = graph.add(LearnerNode, parameter_overrides=[Parameter('max_iterations', value=3)])
    assert graph.spin_until(lambda: learner.session is not None, timeout=30)
    mallory = graph.add(Probe, topics={}, name='mallory')
    junk = mallory.publisher('query/features', Float64MultiArray, LATCHED)
    sim = graph.add(UserProxyNode)
    bad = Float64MultiArray(data=[1.0, 2.0])
    end = time.monotonic() + 2.0
    while time.monotonic() < end:                # the latched query drowns in junk (depth 1)
        for _ in range(50):
            junk.publish(bad)
        graph.executor.spin_once(timeout_sec=0)
    graph.remove(mallory)
    assert sim.rejected > 100
    assert graph.spin_until(lambda: learner.session.done, timeout=30), (
        learner.session.iteration, sim.rejected)
