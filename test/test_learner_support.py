"""ROS-free pieces of the learner node: paced requests, liveness, derived answers."""

import numpy as np
from pref_learning_ros.core.derived_answers import answer_uniform, derived_choice
from pref_learning_ros.core.model import Sense
from pref_learning_ros.core.users import make_choice_model, SimulatedUser
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig
from pref_learning_ros.nodes.learner_support import RequestPlan, waiting_reason
import pytest


def test_requests_are_paced_by_a_window_and_resent_after_the_timeout():
    plan = RequestPlan('t', n=200, block=1, window=8, timeout=2.0)
    assert len(plan.rows) == 200
    first = plan.due(0.0)
    assert first == [f't.{k}' for k in range(8)] and plan.due(0.1) == []
    plan.reply('t.0', 0.2)
    plan.reply('t.5', 0.2)
    assert plan.due(0.3) == ['t.8', 't.9']                  # freed slots take new requests
    assert plan.last_progress == 0.2
    again = plan.due(2.05)                                  # 6 of the first 8 timed out
    assert again == ['t.1', 't.2', 't.3', 't.4', 't.6', 't.7']
    for rid in plan.rows:                                   # a returning planner finishes
        plan.reply(rid, 3.0)
    assert plan.complete and plan.due(4.0) == []


def test_a_serial_planner_is_never_idle_and_its_queue_never_overflows():
    """Simulated: one planner serving requests in order, 1 ms + 0.1 ms per weight each."""
    for block in (1, 7, 50, 200):
        plan = RequestPlan('t', n=200, block=block, window=8, timeout=2.0)
        now, queue, busy = 0.0, [], 0.0
        while not plan.complete:
            queue += plan.due(now)
            assert len(queue) <= 8                          # below a depth-10 queue: no drops
            rid = queue.pop(0)
            rows = plan.rows[rid]
            now += 0.001 + 0.0001 * (rows.stop - rows.start)
            busy += 0.001 + 0.0001 * (rows.stop - rows.start)
            plan.reply(rid, now)
        assert now == pytest.approx(busy)                   # no waiting for a timeout
        assert now < 1.0, (block, now)


def test_bad_plan_settings_are_refused():
    for kw in ({'n': 0}, {'block': 0}, {'window': 0}, {'timeout': 0.0}):
        args = {'token': 't', 'n': 5, 'block': 1, 'window': 1, 'timeout': 1.0, **kw}
        with pytest.raises(ValueError):
            RequestPlan(**args)


def _why(now, **kw):
    base = {'building': False, 'asking': False, 'has_planner': True, 'since': 0.0,
            'planner_timeout': 5.0, 'answer_timeout': 120.0, 'query_opened': None}
    return waiting_reason(now, **{**base, **kw})


def test_waiting_reasons_name_the_missing_party_after_the_timeout():
    assert _why(4.9, building=True, has_planner=False) is None
    assert _why(5.0, building=True, has_planner=False) == 'no planner'
    assert _why(6.0, building=True) == 'no planner reply for 5 s'
    assert _why(6.0, building=True, planner_timeout=0.0) is None          # 0 disables
    assert _why(119.0, asking=True, query_opened=0.0) is None
    assert _why(120.0, asking=True, query_opened=0.0) == 'no answer for 120 s'
    assert _why(1e6, asking=True, query_opened=0.0, answer_timeout=0.0) is None
    assert _why(1e6) is None                                               # done: never


def test_derived_answers_depend_on_query_content_only():
    fa, fb = np.array([1.0, 2.0, 0.5]), np.array([1.5, 0.0, 0.5])
    u = answer_uniform(0, 3, 4, fa, fb)
    assert 0.0 <= u < 1.0 and u == answer_uniform(0, 3, 4, fa.copy(), fb.copy())
    others = {answer_uniform(0, 3, 5, fa, fb), answer_uniform(1, 3, 4, fa, fb),
              answer_uniform(0, 4, 4, fa, fb), answer_uniform(0, 3, 4, fb, fa),
              answer_uniform(0, 3, 4, fa + 1e-15, fb)}
    assert u not in others and len(others) == 5
    user = SimulatedUser(np.array([0.2, 0.3, 0.5]), Sense.REWARD,
                         make_choice_model('logistic'), np.random.default_rng(0))
    p_a = user.prob_a(fa, fb)
    picks = [derived_choice(user, 0, 0, q, fa, fb) for q in range(1, 4001)]
    assert abs(np.mean(np.array(picks) == 0) - p_a) < 0.03          # P(A) as the model says


def test_derived_core_run_differs_from_the_stream_run_only_in_the_answer_source():
    scen = load_scenario('mobile-s')
    cfg = SimulationConfig(seed=0, iterations=6)
    stream, again = run_once(scen, cfg, 1), run_once(scen, cfg, 1, derived=False)
    assert stream == again                      # the paper's protocol is unchanged
    derived = run_once(scen, cfg, 1, derived=True)
    assert derived['true_weights'] == stream['true_weights']
    assert derived['queries'][0] == stream['queries'][0]
    assert derived == run_once(scen, cfg, 1, derived=True)


def _status_of(learner, stop_threshold):
    from types import SimpleNamespace

    from pref_learning_ros.core.session import Session
    from pref_learning_ros.nodes.learner_support import status_doc
    node = SimpleNamespace(session=Session(learner, 10, stop_threshold), state='asking',
                           max_iterations=10, failed=None, waiting=None, build_s=None,
                           replies=[], requests=[], _t_query=None, ack=0, accepted=0,
                           rejected=0, dropped=0, heartbeat=0, instance='x', journal=None,
                           cfg={}, nav=None, latencies_ms=[], _last='',
                           stop_threshold=stop_threshold)
    return status_doc(node)


def test_status_says_the_stop_promise_in_words():
    """The lookahead learner's status carries its stop's promise; the paper's learner none."""
    from pref_learning_ros.core.learning import Learner
    from pref_learning_ros.core.lookahead import LookaheadLearner, VARIANTS
    from test_lookahead import small_bank
    bank = small_bank(n=30, seed=9)
    doc = _status_of(LookaheadLearner(bank, VARIANTS['lookahead']), 0.05)
    assert doc['stop_promise'] == ('at most 1 in 10 chance the path is more than 5 % worse '
                                   'than your best')
    assert 'stop_promise' not in _status_of(LookaheadLearner(bank, VARIANTS['lookahead']), 0.0)
    assert 'stop_promise' not in _status_of(Learner(bank), 0.05)
