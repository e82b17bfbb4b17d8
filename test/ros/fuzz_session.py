"""
The fuzz campaign on one live session, shared by ``test_fuzz.py`` and ``scripts/stress.py``.

Planner, learner and proxies run in one process; every subscription callback of every node
gets ``per_topic`` hostile messages (``fuzz_messages``), a smaller share also goes over DDS,
and then the real simulated user answers: the session must equal the core run.
"""

from __future__ import annotations

import io
import os
from typing import Any, Callable

import fuzz_messages as fm
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
import msg_adapters as ma
import numpy as np
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig
from pref_learning_ros.nodes.console_node import ConsoleNode
from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from pref_learning_ros.nodes.user_proxy_node import UserProxyNode
from probe import Probe
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray, String

SCEN = load_scenario('mobile-s')
NAMES = SCEN.feature_names
ITERATIONS = 10


def _p(**kw: Any) -> list[Parameter]:
    return [Parameter(k, value=v) for k, v in kw.items()]


def _belief(learner: LearnerNode) -> tuple:
    """Return what hostile input must not change: replies, answers, open query, estimate."""
    s = learner.session
    if s is None:
        return (len(learner.replies), None)
    return (len(learner.replies), s.iteration, s.current.id if s.current else None,
            len(s.learner.history), np.asarray(s.learner.estimate()).tobytes())


def _fuzz_build(graph: Any, learner: LearnerNode, per_topic: int, counts: dict) -> None:
    """F2 and other forged replies while Ω is being built (no planner yet)."""
    rid = next(iter(learner.requests))
    rows = learner.requests[rid]
    paths = SCEN.planner(0).optimal_paths(learner.weights[rows])
    template = ma.encode_reply(rid, '/planner', NAMES, paths)

    def deliver(msg: Float64MultiArray) -> None:
        try:                       # a valid reply for our id would be accepted: not junk
            if ma.decode_reply(msg, NAMES).request_id in learner.requests:
                msg.layout.dim[0].label = 'reply other.0 /planner'
        except ValueError:
            pass
        learner.on_reply(msg)
    counts['learner planner/reply'] = fm.drive(fm.replies(template, NAMES), deliver, per_topic)
    assert learner.replies == {} and learner.session is None, 'a forged reply was taken'


def _fuzz_asking(graph: Any, learner: LearnerNode, planner: PlannerNode,
                 per_topic: int, counts: dict) -> None:
    current = learner.session.current.id
    info = {'received_timestamp': 0}
    counts['learner query/answer'] = fm.drive(fm.answers(lambda: current),
                                              lambda m: learner.on_answer(String(data=m), info),
                                              per_topic)
    big = ma.encode_request('big.1', np.ones((20_000, len(NAMES))) / len(NAMES), NAMES)
    counts['planner planner/request'] = fm.drive(fm.requests(NAMES, big), planner.on_request,
                                                 per_topic)
    counts['planner weights'] = fm.drive(fm.weights(NAMES), planner.on_weights, per_topic)


def _fuzz_proxy(user: UserProxyNode, per_topic: int, counts: dict, who: str) -> None:
    counts[f'{who} query/features'] = fm.drive(fm.features(NAMES), user.on_features, per_topic)
    counts[f'{who} query/summary'] = fm.drive(fm.summaries(NAMES), user.on_summary, per_topic)


def _fuzz_operator(graph: Any, per_topic: int, counts: dict) -> UserProxyNode:
    r, w = os.pipe()
    keys = os.fdopen(r, 'r')
    screen = io.StringIO()
    op = graph.add(UserProxyNode, input_stream=keys, output_stream=screen,
                   parameter_overrides=_p(mode='operator'),
                   cli_args=['--ros-args', '-r', '__node:=operator', '-r',
                             'query/answer:=fuzz/answer'])
    _fuzz_proxy(op, per_topic, counts, 'operator')
    for name, strat, fn in (('query/path_a', fm.paths(), op.on_path_a),
                            ('query/path_b', fm.paths(), op.on_path_b),
                            ('planner/map', fm.grids(), op.on_map)):
        counts[f'operator {name}'] = fm.drive(strat, fn, per_topic)

    def key(line: str) -> None:
        try:
            op._key(line)
        except ValueError:
            pass                   # what _read_keys prints to the operator
    counts['operator keyboard'] = fm.drive(fm.keys(), key, per_topic)
    os.close(w)
    op._reader.join(timeout=5)
    keys.close()
    return op


def _fuzz_dds(graph: Any, learner: LearnerNode, per_topic: int, counts: dict) -> None:
    """Send a share of the junk through the middleware too, then take the publishers away."""
    mallory = graph.add(Probe, topics={}, name='mallory')
    current = learner.session.current.id
    topics: list[tuple[str, Any, Any, Callable[[Any], Any]]] = [
        ('query/answer', String, fm.answers(lambda: current), lambda m: String(data=m)),
        ('planner/reply', Float64MultiArray, fm.junk_arrays(), lambda m: m),
        ('planner/request', Float64MultiArray, fm.junk_arrays(), lambda m: m),
    ]
    for topic, mtype, strat, wrap in topics:
        pub = mallory.publisher(topic, mtype)
        counts[f'dds {topic}'] = fm.drive(strat, lambda m: pub.publish(wrap(m)), per_topic)
        graph.spin_for(0.3)
    graph.spin_for(1.0)
    graph.nodes.remove(mallory)
    graph.executor.remove_node(mallory)
    mallory.destroy_node()


def campaign(graph: Any, per_topic: int, dds_per_topic: int, seed: int = 0,
             run: int = 0) -> dict:
    """Run the whole campaign; return message counts per subscription and the outcome."""
    counts: dict[str, int] = {}
    learner = graph.add(LearnerNode, parameter_overrides=_p(seed=seed, run=run,
                                                            max_iterations=ITERATIONS))
    _fuzz_build(graph, learner, per_topic, counts)
    planner = graph.add(PlannerNode, parameter_overrides=_p(start_goal_pair=run % 3))
    assert graph.spin_until(lambda: learner.session is not None, timeout=60)
    before = _belief(learner)
    _fuzz_asking(graph, learner, planner, per_topic, counts)
    sim = UserProxyNode(context=graph.context, parameter_overrides=_p(seed=seed, run=run))
    _fuzz_proxy(sim, per_topic, counts, 'proxy')
    assert sim.answered == set(), f'the proxy answered junk: {sim.answered}'
    op = _fuzz_operator(graph, per_topic, counts)
    _fuzz_dds(graph, learner, dds_per_topic, counts)
    graph.spin_for(0.5)
    after = _belief(learner)
    assert after == before, f'hostile input changed the belief: {before[:-1]} -> {after[:-1]}'
    graph.nodes.remove(op)
    graph.executor.remove_node(op)
    op.destroy_node()
    graph.nodes.append(sim)
    graph.executor.add_node(sim)
    assert graph.spin_until(lambda: learner.session.done, timeout=60), 'the session stalled'
    rec = run_once(SCEN, SimulationConfig(seed=seed, iterations=ITERATIONS), run)
    hist = learner.session.learner.history
    return {'counts': counts, 'answers': ''.join('AB'[a.choice] for a in hist),
            'core_answers': ''.join(rec['answers']),
            'queries': [[a.i, a.j] for a in hist], 'core_queries': rec['queries'],
            'faults': {n.get_name(): getattr(n, 'faults', 0) for n in (learner, planner, sim)},
            'rejected': {'learner': learner.rejected, 'planner': planner.rejected,
                         'proxy': sim.rejected, 'operator': op.rejected}}


def _callback(node: Any, topic: str) -> Callable[[Any], None]:
    """Return the subscription callback of ``node`` on ``topic`` (as the executor calls it)."""
    return next(s.callback for s in node.subscriptions if s.topic_name == f'/{topic}')


def nav_campaign(graph: Any, scenario_path: str, per_topic: int) -> dict:
    """
    Fuzz a map-scenario learner's pose and map inputs (no planner: Ω is never built).

    Every refusal must be a reason (``ValueError``), never an internal error (``faults``).
    """
    learner = graph.add(LearnerNode, parameter_overrides=_p(scenario=scenario_path))
    scen = learner.nav.scenario
    counts = {}
    for topic, strat in (('goal_pose', fm.poses(PoseStamped)),
                         ('initialpose', fm.poses(PoseWithCovarianceStamped)),
                         ('amcl_pose', fm.poses(PoseWithCovarianceStamped)),
                         ('map', fm.maps(scen.grid.width, scen.grid.height)),
                         ('zone_mask', fm.maps(scen.grid.width, scen.grid.height))):
        counts[f'learner {topic}'] = fm.drive(strat, _callback(learner, topic), per_topic)
    return {'counts': counts, 'faults': learner.faults, 'rejected': learner.rejected,
            'map_live': learner.nav.map_input.live}


def console_campaign(graph: Any, per_topic: int) -> dict:
    """Fuzz every subscription of the console node; its page state must stay JSON."""
    console = graph.add(ConsoleNode, parameter_overrides=_p(port=0))
    counts = {}
    for topic, strat in (('query/status', fm.statuses()), ('query/summary', fm.summaries(NAMES)),
                         ('query/path_a', fm.paths()), ('query/path_b', fm.paths()),
                         ('plan', fm.paths()), ('plan/features', fm.junk_arrays()),
                         ('planner/map', fm.grids())):
        counts[f'console {topic}'] = fm.drive(strat, _callback(console, topic), per_topic)
    return {'counts': counts, 'rejected': console.rejected,
            'state': console.state.snapshot()[1]}
