"""The learner's typed services and action, and the planner as a service, in one process."""

import json

from pref_learning_ros.core.metrics import weight_error
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import run_once, SimulationConfig, true_weights
from pref_learning_ros.nodes.common import LATCHED
from pref_learning_ros.nodes.learner_action import CANCELED
from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
import pytest
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.parameter import Parameter

pytest.importorskip('pref_learning_interfaces')
from action_msgs.msg import GoalStatus  # noqa: E402, I100
from msg_adapters import typed  # noqa: E402
from pref_learning_interfaces.action import LearnPreference  # noqa: E402
from pref_learning_interfaces.msg import Query  # noqa: E402
from pref_learning_interfaces.srv import Answer, ComputePaths, GetStatus, Undo  # noqa: E402

SCEN = load_scenario('mobile-s')
WORD = {'A': 'A', 'B': 'B', '=': 'same'}


def _p(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


class Client:
    """A test client node: services and the action of the learner, called synchronously."""

    def __init__(self, graph, learner='/learner'):
        self.graph = graph
        self.node = graph.add(Node, node_name='iface_client')
        self.answer = self.node.create_client(Answer, f'{learner}/answer')
        self.undo_c = self.node.create_client(Undo, f'{learner}/undo')
        self.status_c = self.node.create_client(GetStatus, f'{learner}/status')
        self.action = ActionClient(self.node, LearnPreference, f'{learner}/learn')
        self.feedback = []
        self.queries = []
        self.node.create_subscription(Query, 'query/typed', self.queries.append, LATCHED)

    def call(self, client, req):
        assert self.graph.spin_until(client.service_is_ready)
        f = client.call_async(req)
        assert self.graph.spin_until(f.done)
        return f.result()

    def say(self, qid, choice):
        return self.call(self.answer, Answer.Request(query_id=qid, choice=choice))

    def take_back(self, qid):
        return self.call(self.undo_c, Undo.Request(query_id=qid))

    def status(self):
        return self.call(self.status_c, GetStatus.Request()).status

    def send_goal(self, **kw):
        assert self.graph.spin_until(self.action.server_is_ready)
        f = self.action.send_goal_async(LearnPreference.Goal(**kw),
                                        feedback_callback=lambda m: self.feedback.append(
                                            m.feedback))
        assert self.graph.spin_until(f.done)
        return f.result()

    def result(self, gh, timeout=10.0):
        f = gh.get_result_async()
        assert self.graph.spin_until(f.done, timeout)
        return f.result()


def start(graph, iterations=5, planner=True, **kw):
    if planner:
        graph.add(PlannerNode, parameter_overrides=_p(start_goal_pair=kw.get('run', 0) % 3))
    learner = graph.add(LearnerNode, parameter_overrides=_p(max_iterations=iterations, **kw))
    client = Client(graph)
    if planner:
        assert graph.spin_until(lambda: learner.session is not None, 30)
    return learner, client


def test_answer_and_undo_services_accept_and_reject_with_reasons(graph):
    learner, c = start(graph, iterations=4)
    assert c.status().state == 'asking' and c.status().query_id == 1
    r = c.say(1, 'maybe')
    assert not r.accepted and "choice must be 'A', 'B' or 'same'" in r.reason
    assert r.has_next and r.next_query_id == 1
    r = c.say(7, 'A')
    assert not r.accepted and r.reason == 'query 7 is not the current query (1)'
    r = c.take_back(1)
    assert not r.accepted and r.reason == 'nothing to undo: there is no answer to undo'
    assert learner.session.iteration == 0 and learner.rejected == 3
    r = c.say(1, 'a')
    assert r.accepted and r.reason == '' and (r.has_next, r.next_query_id) == (True, 2)
    r = c.say(1, 'B')                                           # stale: already answered
    assert not r.accepted and r.reason == 'query 1 was already answered'
    r = c.take_back(2)
    assert not r.accepted and r.reason == 'undo names query 2, the last answered is 1'
    r = c.take_back(1)
    assert r.accepted and (r.has_next, r.next_query_id) == (True, 1)
    assert learner.session.iteration == 0
    for qid in (1, 2, 3):
        assert c.say(qid, 'same' if qid == 2 else 'B').accepted
    st = c.status()
    assert (st.state, st.iteration, st.query_id, st.has_query) == ('asking', 3, 4, True)
    assert st.accepted == 5 and st.rejected == 5 and len(st.estimate) == SCEN.dim
    assert st.last == 'accepted 3:B' and list(st.feature_names) == list(SCEN.feature_names)
    assert c.say(4, 'A').accepted
    r = c.say(5, 'A')
    assert not r.accepted and r.reason.startswith('no query is open (iteration budget')
    assert not r.has_next and c.status().state == 'done'
    # the typed query topic carried every query asked, with what differs and how to answer
    assert graph.spin_until(lambda: [q.id for q in c.queries][-1:] == [4])
    q = c.queries[-1]
    assert list(q.allowed_answers)[:2] == ['A', 'B'] and len(q.features_a) == SCEN.dim
    assert set(q.differs) <= set(SCEN.feature_names) and q.path_a.poses


def test_answer_before_the_bank_is_built_is_refused(graph):
    learner, c = start(graph, planner=False)
    r = c.say(1, 'A')
    assert not r.accepted and r.reason == 'no query yet: Ω is still being built'
    assert not r.has_next and c.status().state == 'building'


@pytest.mark.parametrize('seed', [0, 4])
def test_action_session_equals_the_core_run(graph, seed):
    run, n = seed, 8
    rec = run_once(SCEN, SimulationConfig(seed=seed, iterations=n), run, derived=True)
    learner, c = start(graph, iterations=n, seed=seed, run=run)
    gh = c.send_goal(max_questions=0, stop_threshold=-1.0)
    assert gh.accepted
    assert graph.spin_until(lambda: len(c.feedback) == 1)
    for k, a in enumerate(rec['answers']):
        fb = c.feedback[-1]
        assert (fb.iteration, fb.has_query, fb.query_id) == (k, True, k + 1)
        r = c.say(fb.query_id, WORD[a])
        assert r.accepted
        assert graph.spin_until(lambda: len(c.feedback) == k + 2)   # one per answer
    assert not c.feedback[-1].has_query and c.feedback[-1].iteration == n
    res = c.result(gh)
    assert res.status == GoalStatus.STATUS_SUCCEEDED
    out = res.result
    assert list(out.answers) == [f'{k + 1}:{a}' for k, a in enumerate(rec['answers'])]
    assert out.iterations == n and out.stop_reason == f'iteration budget of {n} reached'
    assert [[a.i, a.j] for a in learner.session.learner.history] == rec['queries']
    w_u = true_weights(SCEN, seed, run)
    assert weight_error(out.learned_weights, w_u) == pytest.approx(rec['weight_error'][-1],
                                                                   rel=1e-9, abs=1e-12)
    assert list(c.feedback[-1].estimate) == pytest.approx(list(out.learned_weights))
    assert out.preferred_path.poses and list(out.feature_names) == list(SCEN.feature_names)


def test_cancel_ends_the_session_journals_it_and_a_second_goal_is_rejected(graph, tmp_path):
    learner, c = start(graph, iterations=6, session='iface', journal_folder=str(tmp_path))
    gh = c.send_goal(max_questions=5, stop_threshold=-1.0)
    assert gh.accepted
    second = c.send_goal()
    assert not second.accepted
    assert learner._last.startswith('rejected LearnPreference goal: a LearnPreference goal '
                                    'is already active')
    assert c.say(1, 'A').accepted and c.say(2, 'B').accepted
    cf = gh.cancel_goal_async()
    assert graph.spin_until(cf.done)
    res = c.result(gh)
    assert res.status == GoalStatus.STATUS_CANCELED
    assert res.result.stop_reason == CANCELED and list(res.result.answers) == ['1:A', '2:B']
    r = c.say(3, 'A')
    assert not r.accepted and r.reason == f'no query is open ({CANCELED})'
    assert c.status().state == 'done'
    lines = [json.loads(t) for t in (tmp_path / 'iface.journal').read_text().splitlines()[1:]]
    assert [(e['kind'], e['query_id']) for e in lines] == [('answer', 1), ('answer', 2),
                                                           ('cancel', 3)]
    again = c.send_goal(max_questions=3, stop_threshold=-1.0)   # reopens where it stopped
    assert again.accepted
    assert graph.spin_until(lambda: learner.session.current is not None)
    assert learner.session.current.id == 3 and c.say(3, 'A').accepted
    res = c.result(again)
    assert res.status == GoalStatus.STATUS_SUCCEEDED and res.result.iterations == 3


def test_goal_above_the_budget_is_rejected(graph):
    learner, c = start(graph, iterations=3)
    assert not c.send_goal(max_questions=4).accepted
    assert "max_questions 4 is above the learner's max_iterations 3" in learner._last


class OwnPlanner(Node):
    """A robot's own planner: nothing but ``ComputePaths`` (``error`` set: it always fails)."""

    def __init__(self, name, error='', **kwargs):
        super().__init__(name, **kwargs)
        self.planner, self.error, self.calls = SCEN.planner(0), error, 0
        self.create_service(ComputePaths, '~/compute_paths', self.on_request)

    def on_request(self, request, response):
        self.calls += 1
        req = request.request
        if self.error:
            response.reply = typed.plan_reply(req.request_id, self.get_name(),
                                              SCEN.feature_names, error=self.error)
            return response
        paths = self.planner.optimal_paths(typed.request_weights(req, SCEN.feature_names))
        response.reply = typed.plan_reply(req.request_id, self.get_name(), SCEN.feature_names,
                                          paths)
        return response


def test_planner_services_build_the_bank_first_reply_wins_dead_one_ignored(graph):
    broken = graph.add(OwnPlanner, name='own_broken', error='map not loaded')
    names = ['/own_a/compute_paths', '/own_b/compute_paths', '/own_broken/compute_paths',
             '/dead/compute_paths']
    learner, _ = start(graph, planner=False, planner_services=names, bank_size=64,
                       request_block=8)
    # only a failing planner (and a dead name): every reply is refused, nothing is built
    assert graph.spin_until(lambda: learner.rejected >= 1)
    assert learner._last == 'rejected request {}: own_broken: map not loaded'.format(
        next(iter(learner.requests)))
    graph.spin_for(0.5)
    assert learner.session is None and broken.calls >= 1
    own = [graph.add(OwnPlanner, name=n) for n in ('own_a', 'own_b')]   # they come up later
    assert graph.spin_until(lambda: learner.session is not None, 30)
    assert set(learner.reply_from.values()) <= {'own_a', 'own_b'}
    assert len(learner.reply_from) == len(learner.requests) == 8
    assert sum(o.calls for o in own) >= 8
    # the bank is the one the topic planner builds: same weights, same paths
    ref = graph.add(PlannerNode, parameter_overrides=_p(start_goal_pair=0),
                    cli_args=['--ros-args', '-r', '__node:=topic_planner'])
    topic = graph.add(LearnerNode, parameter_overrides=_p(bank_size=64, request_block=8),
                      cli_args=['--ros-args', '-r', '__node:=topic_learner'])
    assert graph.spin_until(lambda: topic.session is not None, 30) and ref is not None
    assert [p.features.tolist() for p in learner.bank.paths] == \
        [p.features.tolist() for p in topic.bank.paths]


def test_planner_node_serves_compute_paths(graph):
    graph.add(PlannerNode)
    c = graph.add(Node, node_name='plan_client')
    cl = c.create_client(ComputePaths, '/planner/compute_paths')
    assert graph.spin_until(cl.service_is_ready)
    w = SCEN.weight_space.sample(__import__('numpy').random.default_rng(0), 3)
    f = cl.call_async(ComputePaths.Request(request=typed.plan_request('t.1', w,
                                                                      SCEN.feature_names)))
    assert graph.spin_until(f.done)
    rep = f.result().reply
    assert (rep.request_id, rep.planner, rep.error) == ('t.1', '/planner', '')
    paths = typed.reply_paths(rep, SCEN.feature_names, 3)
    want = SCEN.planner(0).optimal_paths(w)
    assert [p.features.tolist() for p in paths] == [p.features.tolist() for p in want]
    bad = cl.call_async(ComputePaths.Request(request=typed.plan_request('t.2', w,
                                                                        ['x', 'y'])))
    assert graph.spin_until(bad.done)
    rep = bad.result().reply
    assert rep.request_id == 't.2' and 'feature names' in rep.error and not rep.paths


def test_topic_answers_feed_the_goal_and_services_see_them(graph):
    from std_msgs.msg import String
    learner, c = start(graph, iterations=3)
    gh = c.send_goal()
    assert gh.accepted and graph.spin_until(lambda: len(c.feedback) == 1)
    pub = c.node.create_publisher(String, 'query/answer', 10)
    assert graph.spin_until(lambda: pub.get_subscription_count() > 0)
    pub.publish(String(data='1 B'))                      # the topic, through take_answer too
    assert graph.spin_until(lambda: len(c.feedback) == 2)
    assert (c.feedback[-1].iteration, c.feedback[-1].query_id) == (1, 2)
    r = c.take_back(1)                                   # a service undoes a topic answer
    assert r.accepted and r.next_query_id == 1
    assert graph.spin_until(lambda: len(c.feedback) == 3) and c.feedback[-1].iteration == 0
    pub.publish(String(data='1 junk'))                   # refused on the topic: no feedback
    graph.spin_for(0.3)
    assert len(c.feedback) == 3
    assert learner._last.startswith("rejected answer: cannot read answer '1 junk'")
    for qid in (1, 2, 3):
        assert c.say(qid, 'A').accepted
    res = c.result(gh)
    assert res.status == GoalStatus.STATUS_SUCCEEDED and list(res.result.answers) == [
        '1:A', '2:A', '3:A']


def test_goal_aborts_when_the_learner_fails_or_a_robot_pair_takes_the_answers(graph):
    from types import SimpleNamespace
    from pref_learning_ros.nodes.learner_action import PAIRS
    learner, c = start(graph, iterations=4)
    gh = c.send_goal()
    assert gh.accepted and graph.spin_until(lambda: len(c.feedback) == 1)
    learner.nav = SimpleNamespace(owns_answers=True, contexts=None, pending=None)   # goal_pose
    res = c.result(gh)
    assert res.status == GoalStatus.STATUS_ABORTED and res.result.stop_reason == PAIRS
    assert not c.send_goal().accepted and learner._last.endswith(PAIRS)
    learner.nav = None
    gh = c.send_goal()
    assert gh.accepted and graph.spin_until(lambda: len(c.feedback) == 2)
    learner._fail('the planner went away (test)')
    res = c.result(gh)
    assert res.status == GoalStatus.STATUS_ABORTED
    assert res.result.stop_reason == 'the planner went away (test)' and not res.result.answers
    assert not c.send_goal().accepted
    assert learner._last == 'rejected LearnPreference goal: the learner failed: the planner ' \
        'went away (test)'


def test_a_planner_service_that_never_answers_is_asked_again_after_the_timeout(graph):
    hung = OwnPlanner('own_hung', context=graph.context)     # up, but never spun: no reply
    try:
        learner, _ = start(graph, planner=False, bank_size=32, request_block=8,
                           request_timeout=0.5,
                           planner_services=['/own_hung/compute_paths', '/own_a/compute_paths'])
        assert graph.spin_until(lambda: learner.typed.pending, 20)
        graph.spin_for(1.2)                                   # two timeouts: resent, not built
        assert learner.session is None and learner.replies == {}
        hung_client = learner.typed.clients[0]                # a resend drops the old call
        assert len(hung_client._pending_requests) == len(learner.requests) == 4
        own = graph.add(OwnPlanner, name='own_a')
        assert graph.spin_until(lambda: learner.session is not None, 30)
        assert set(learner.reply_from.values()) == {'own_a'} and own.calls >= 4
    finally:
        hung.destroy_node()
