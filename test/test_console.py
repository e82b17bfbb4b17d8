"""ROS-free: the console's wording, scene, view model, answer checks and HTTP refusals."""

import http.client
import json
import threading

import numpy as np
from pref_learning_ros.core.learning import Learner
from pref_learning_ros.core.session import AnswerRejected, Session
from pref_learning_ros.display.console_server import (AnswerRefused, check_answer,
                                                      ConsoleServer, ConsoleState)
from pref_learning_ros.display.console_view import ConsoleView
from pref_learning_ros.display.scene import rects_of, scene_of
from pref_learning_ros.display.terminal import driver_strip
from pref_learning_ros.display.wording import (describe, differences, feature_kinds,
                                               zones_that_differ)
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.experiments.simulation import build_bank, run_streams
import pytest

SCEN = load_scenario('mobile-s')
NAMES = SCEN.feature_names
KINDS = feature_kinds(NAMES, 'lattice')


def _vec(**kw):
    return np.array([kw.get(n, 0.0) for n in NAMES])


def test_wording_names_zones_and_time():
    a = _vec(aisle_y4_a=120.0, aisle_y4_b=120.0, aisle_y0_a=30.0, time=500.0)
    b = _vec(aisle_y0_a=150.0, time=520.0)
    text = describe(NAMES, a, b, KINDS, SCEN.display_names())
    assert text == ('A drives 120 m more through each of lower cross aisle (left and middle), '
                    '240 m more in all; 120 m less through bottom aisle (left); takes 20 s less')
    assert zones_that_differ(NAMES, a, b, KINDS) == ['aisle_y4_a', 'aisle_y4_b', 'aisle_y0_a']
    assert describe(NAMES, a, a, KINDS) == 'A and B score the same on every feature'
    # without labels a zone's id is said in words, never as an identifier
    assert describe(NAMES, _vec(aisle_x0_mid=90.0), _vec(), KINDS) == (
        'A drives 90 m more through aisle x0 mid')


def test_wording_says_every_difference_and_per_zone_or_in_all():
    # issue 22: "(and 1 smaller difference)" hid a 20 s time difference, and "120 m more
    # through a, b and c" did not say whether per zone or in all
    a = _vec(aisle_y8_a=120.0, aisle_y8_b=120.0, aisle_y8_c=120.0, aisle_x0_mid=90.0,
             aisle_x5_low=30.0, time=900.0)
    b = _vec(aisle_y4_a=120.0, aisle_y4_b=120.0, aisle_y4_c=120.0, aisle_x15_mid=90.0,
             time=880.0)
    text = describe(NAMES, a, b, KINDS, SCEN.display_names())
    assert 'smaller' not in text and text.endswith('takes 20 s more')
    assert ('120 m more through each of upper cross aisle (left, middle and right), 360 m more '
            'in all') in text
    assert '90 m more through left side aisle; 90 m less through right side aisle' in text
    assert '30 m more through left passage (low)' in text
    many = describe(NAMES, _vec(**{n: 30.0 * (k + 1) for k, n in enumerate(NAMES)}), _vec(),
                    KINDS, SCEN.display_names())
    assert all(label in many for label in SCEN.display_names().values()) and 's more' in many


def test_wording_of_unitless_features():
    names = ('lane', 'speed', 'collision')
    kinds = feature_kinds(names, 'driver')
    text = describe(names, [0.9, 0.2, 0.1], [0.4, 0.2, 0.6], kinds)
    assert text == ('A keeps closer to a lane centre (lane 0.90 vs 0.40). B comes closer to '
                    'the other car (collision 0.60 vs 0.10)')


def test_zone_labels_come_from_the_scenario_and_are_checked(tmp_path):
    from pref_learning_ros.environments import load_scenario as load
    from pref_learning_ros.errors import ScenarioError
    labels = SCEN.display_names()
    assert labels['aisle_y12_a'] == 'top aisle (left)' and len(labels) == 18
    assert scene_of(SCEN)['zones'][9] == {'name': 'aisle_y12_a', 'label': 'top aisle (left)',
                                          'rect': [30.0, 360.0, 150.0, 390.0]}
    base = ('name: t\ngrid: {cell_size: 1.0, width: 4, height: 1}\n'
            'start_goal_pairs: [{start: [0, 0, E], goal: [3, 0]}]\nareas:\n')
    for areas, want in [('  - {name: z, cells: [1, 2, 0, 1], label: dock}\n', {'z': 'dock'}),
                        ('  z: [1, 2, 0, 1]\n', {})]:
        (tmp_path / 'ok.yaml').write_text(base + areas)
        assert load(str(tmp_path / 'ok.yaml')).display_names() == want
    for areas, why in [('  z: {cells: [1, 2, 0, 1], label: 7}\n', 'short text'),
                       ('  z: {cells: [1, 2, 0, 1], colour: red}\n', 'unknown keys'),
                       ('  z: {label: dock}\n', "missing key 'cells'")]:
        (tmp_path / 'bad.yaml').write_text(base + areas)
        with pytest.raises(ScenarioError, match=why):
            load(str(tmp_path / 'bad.yaml'))


@pytest.mark.parametrize('a, b, why', [([1.0], [1.0, 2.0], 'expected'),
                                       ([np.nan] * 19, [0.0] * 19, 'finite')])
def test_wording_rejects_bad_vectors(a, b, why):
    with pytest.raises(ValueError, match=why):
        differences(NAMES, a, b, KINDS)


def test_scene_of_mobile_s_and_driver():
    sc = scene_of(SCEN, 1)
    assert sc['bounds'] == [0.0, 0.0, 480.0, 390.0]
    assert sc['start'][:2] == [15.0, 375.0] and sc['goal'] == [465.0, 15.0]
    assert {z['name'] for z in sc['zones']} == set(NAMES[:-1])
    occupied = sum((x1 - x0) * (y1 - y0) for x0, y0, x1, y1 in sc['obstacles'])
    assert occupied == pytest.approx(SCEN.lattice.occupied.sum() * 30.0 ** 2)
    dr = scene_of(load_scenario('driver'))
    assert len(dr['other']['poses']) == 50 and dr['lanes'] == [-0.17, 0.0, 0.17]
    assert rects_of(np.array([[1, 1, 0, 1]]), 2.0, (1.0, 0.0)) == [[1.0, 0.0, 5.0, 2.0],
                                                                   [7.0, 0.0, 9.0, 2.0]]


def _summary(qid, it, stamp, a, b, **extra):
    nz = {n: float(v) for n, v in zip(NAMES, a) if v}
    nzb = {n: float(v) for n, v in zip(NAMES, b) if v}
    return {'query_id': qid, 'iteration': it, 'max_iterations': 10, 'stamp': stamp,
            'A': nz, 'B': nzb, **extra}


def test_view_shows_a_query_only_when_summary_and_paths_agree():
    st = ConsoleState()
    view = ConsoleView(st, SCEN, 0)
    poses = np.array([[15.0, 15.0, 0.0], [45.0, 15.0, 0.0]])
    view.on_summary(_summary(3, 2, 5.0, _vec(time=10.0), _vec(time=40.0)))
    view.on_path('A', poses, None, 5.0)
    view.on_path('B', poses, None, 4.0)                 # an older query's path B
    assert st.snapshot()[1]['query'] is None
    view.on_path('B', poses, None, 5.0)
    q = st.snapshot()[1]['query']
    assert (q['id'], q['wording'], st.snapshot()[1]['undo_id']) == (3, 'A takes 30 s less', 2)
    view.on_status({'state': 'asking', 'iteration': 2, 'open_regret': 4.0})
    view.on_status({'state': 'asking', 'iteration': 3, 'open_regret': 2.0})
    view.on_status({'state': 'asking', 'iteration': 2, 'open_regret': 4.5})     # an undo
    assert st.snapshot()[1]['regret'] == [[2, 4.5]]
    view.on_summary({'query_id': None, 'state': 'done', 'reason': 'budget', 'iterations': 10})
    assert st.snapshot()[1]['done'] == {'reason': 'budget', 'iterations': 10}
    view.on_status({'state': 'building', 'iteration': 0})          # the learner restarted
    doc = st.snapshot()[1]
    assert (doc['query'], doc['done'], doc['regret'], doc['undo_id']) == (None, None, [], None)


def test_view_rejects_bad_input_and_keeps_its_state():
    st = ConsoleState()
    view = ConsoleView(st, SCEN, 0)
    before = st.snapshot()[1]
    with pytest.raises(ValueError, match='unknown features'):
        view.on_summary({'query_id': 1, 'A': {'warp': 1.0}, 'B': {}})
    with pytest.raises(ValueError, match='finite'):
        view.on_path('A', np.array([[np.inf, 0.0, 0.0]]), None, 1.0)
    with pytest.raises(ValueError, match="'A' or 'B'"):
        view.on_path('C', np.zeros((1, 3)), None, 1.0)
    assert st.snapshot()[1] == before


def test_check_answer_names_the_current_query():
    doc = {'query': {'id': 4, 'equal_answers': False}, 'undo_id': 3}
    assert check_answer(doc, 4, 'a') == '4 A' and check_answer(doc, 3, 'undo') == '3 undo'
    for qid, word, why in [(3, 'A', 'not the open query'), (4, 'same', 'about the same'),
                           (4, 'C', 'one of'), ('4', 'A', 'integer'), (True, 'A', 'integer'),
                           (4, 'undo', 'last answered is 3')]:
        with pytest.raises(AnswerRefused, match=why):
            check_answer(doc, qid, word)
    assert check_answer({**doc, 'query': {'id': 4, 'equal_answers': True}}, 4, 'same') == \
        '4 same'
    with pytest.raises(AnswerRefused, match='no query'):
        check_answer({'query': None, 'undo_id': None}, 1, 'B')


@pytest.fixture
def server():
    st = ConsoleState()
    st.update(query={'id': 2, 'equal_answers': False}, undo_id=1)
    sent = []
    srv = ConsoleServer(st, sent.append, '127.0.0.1', 0, keepalive=0.2).start()
    yield srv, sent
    srv.stop()


def _request(srv, method, path, body=None, **headers):
    conn = http.client.HTTPConnection('127.0.0.1', srv.port, timeout=5)
    data = json.dumps(body).encode() if body is not None else None
    if data is not None:
        headers.setdefault('Content-Type', 'application/json')
    conn.request(method, path, body=data, headers=headers)
    r = conn.getresponse()
    out = r.status, r.read()
    conn.close()
    return out


def test_server_serves_the_page_and_takes_a_checked_answer(server):
    srv, sent = server
    own = f'http://127.0.0.1:{srv.port}'
    status, page = _request(srv, 'GET', '/')
    assert status == 200 and b'console.js' in page
    assert _request(srv, 'GET', '/console.js')[0] == 200
    assert json.loads(_request(srv, 'GET', '/state')[1])['query']['id'] == 2
    status, body = _request(srv, 'POST', '/answer', {'query_id': 2, 'answer': 'B'}, Origin=own)
    assert (status, json.loads(body), sent) == (200, {'sent': '2 B', 'taken': "sent '2 B'"},
                                                ['2 B'])


def test_an_answer_the_learner_cannot_take_is_refused_with_its_reason():
    # issue 22: after a kill, a click on A showed no message and the answer was gone
    from pref_learning_ros.display.answer_ack import check_learner
    st = ConsoleState()
    st.update(query={'id': 2, 'equal_answers': False}, undo_id=1,
              learner={'alive': False, 'reason': 'the learner has stopped'})
    sent = []

    def submit(text):                       # as the console node's: check, publish, wait
        check_learner(st, grace=0.2)
        sent.append(text)
        raise AnswerRefused('the learner has not acknowledged it', 504)

    srv = ConsoleServer(st, submit, '127.0.0.1', 0).start()
    own = f'http://127.0.0.1:{srv.port}'
    try:
        status, body = _request(srv, 'POST', '/answer', {'query_id': 2, 'answer': 'A'},
                                Origin=own)
        assert status == 503 and 'has stopped' in json.loads(body)['error'] and sent == []
        threading.Timer(0.05, lambda: st.update(learner={'alive': True})).start()
        status, body = _request(srv, 'POST', '/answer', {'query_id': 2, 'answer': 'A'},
                                Origin=own)                   # a lapse shorter than grace
        assert (status, json.loads(body)['error']) == (504, 'the learner has not acknowledged '
                                                            'it')
        assert sent == ['2 A']
    finally:
        srv.stop()


def test_a_wrong_token_gets_a_page_for_a_person_not_json():
    st = ConsoleState()
    srv = ConsoleServer(st, print, '127.0.0.1', 0, token='s3cret').start()
    try:
        conn = http.client.HTTPConnection('127.0.0.1', srv.port, timeout=5)
        conn.request('GET', '/?token=wrong')
        r = conn.getresponse()
        page = r.read().decode()
        assert r.status == 403 and r.getheader('Content-Type').startswith('text/html')
        assert 'needs its full link' in page and '?token=' in page and '{' not in page
        conn.close()
        assert json.loads(_request(srv, 'GET', '/state?token=wrong')[1]) == {
            'error': 'missing or wrong token'}
    finally:
        srv.stop()


def test_server_refuses_other_origins_hosts_and_stale_answers(server):
    srv, sent = server
    own = f'http://127.0.0.1:{srv.port}'
    ok = {'query_id': 2, 'answer': 'A'}
    cases = [
        (('POST', '/answer', ok), {'Origin': 'http://evil.example'}, 403),
        (('POST', '/answer', ok), {}, 403),                                  # no Origin
        (('POST', '/answer', ok), {'Origin': own, 'Sec-Fetch-Site': 'cross-site'}, 403),
        (('GET', '/state', None), {'Host': 'evil.example:80'}, 403),         # DNS rebinding
        (('GET', '/state', None), {'Origin': 'http://evil.example'}, 403),
        (('POST', '/answer', {'query_id': 1, 'answer': 'A'}), {'Origin': own}, 409),
        (('POST', '/answer', ok), {'Origin': own, 'Content-Type': 'text/plain'}, 415),
        (('GET', '/../setup.py', None), {}, 404),
    ]
    for (method, path, body), headers, want in cases:
        assert _request(srv, method, path, body, **headers)[0] == want, (path, headers)
    assert sent == [] and srv.refused == len(cases)


def test_server_with_a_token_refuses_requests_without_it():
    st = ConsoleState()
    st.update(query={'id': 1}, undo_id=None)
    with pytest.raises(ValueError, match='needs a token'):
        ConsoleServer(st, print, '0.0.0.0', 0)
    srv = ConsoleServer(st, print, '127.0.0.1', 0, token='s3cret').start()
    try:
        assert _request(srv, 'GET', '/')[0] == 403
        assert _request(srv, 'GET', '/?token=wrong')[0] == 403
        assert _request(srv, 'GET', '/?token=s3cret')[0] == 200
        assert _request(srv, 'GET', '/state', **{'X-Console-Token': 's3cret'})[0] == 200
        assert _request(srv, 'GET', '/state')[0] == 403
        assert _request(srv, 'GET', '/events')[0] == 403
        assert _request(srv, 'GET', '/console.js')[0] == 200        # static code: public
    finally:
        srv.stop()


def test_a_port_in_use_is_a_clear_error(server):
    srv, _ = server
    with pytest.raises(ValueError, match=f'cannot serve on 127.0.0.1:{srv.port}.*port'):
        ConsoleServer(ConsoleState(), print, '127.0.0.1', srv.port)


def test_event_stream_pushes_each_new_state(server):
    srv, _ = server
    conn = http.client.HTTPConnection('127.0.0.1', srv.port, timeout=5)
    conn.request('GET', '/events')
    r = conn.getresponse()
    assert r.status == 200 and r.getheader('Content-Type') == 'text/event-stream'

    def read_event():
        lines = []
        while True:
            line = r.fp.readline().decode().rstrip('\n')
            if line == '' and lines:
                return lines
            if line and not line.startswith(':'):
                lines.append(line)

    first = read_event()
    assert first[1] == 'event: state'
    threading.Timer(0.1, lambda: srv.state.update(query={'id': 3})).start()
    second = read_event()
    assert json.loads(second[2][len('data: '):])['query'] == {'id': 3}
    conn.close()


@pytest.fixture(scope='module')
def bank():
    return build_bank(SCEN, 0, SCEN.weight_space.sample(run_streams(0, 0).bank, 200))


def test_session_undo_replays_all_but_the_last_answer(bank):
    seed = run_streams(0, 0).selector_seed
    s = Session(Learner(bank, p=SCEN.p, seed=seed), max_iterations=3)
    first = s.current
    s.submit(1, 0)
    second = s.current
    s.submit(2, 1)
    third = s.current
    with pytest.raises(AnswerRejected, match='last answered is 2'):
        s.undo(1)
    assert s.undo(2).choice == 1 and s.current == second and s.iteration == 1
    s.submit(2, 1)
    assert s.current == third
    s.submit(3, 0)
    assert s.done and s.undo().query_id == 3 and s.current == third and not s.done
    s.undo()
    s.undo()
    assert s.current == first and s.iteration == 0
    with pytest.raises(AnswerRejected, match='nothing to undo'):
        s.undo()


def test_driver_strip_places_cars_between_the_lanes():
    t = np.arange(1, 6) * 0.1
    a = np.column_stack([np.full(5, -0.17), np.linspace(0, 1, 5), np.zeros(5)])
    b = np.column_stack([np.full(5, 0.17), np.linspace(0, 2, 5), np.zeros(5)])
    o = np.column_stack([np.full(5, 0.17), np.linspace(0, 3, 5), np.zeros(5)])
    rows = driver_strip({'A': a, 'B': b, 'o': o}, (-0.17, 0.0, 0.17), t, rows=5,
                        width=21, span=(-0.2, 0.2)).splitlines()
    assert len(rows) == 6 and rows[1].startswith('   0.5')
    strip = rows[1][8:29]
    assert strip.index('A') < strip.index('|') < strip.index('*')       # B and o share a lane
    assert rows[1].endswith('A +1.00  B +2.00  o +3.00')
    with pytest.raises(ValueError, match='at least one'):
        driver_strip({})


def test_answer_outcome_from_the_learner_status():
    from pref_learning_ros.display import answer_ack as ack
    before = {'instance': 'i1', 'accepted': 3, 'rejected': 1, 'ack': '3:A'}
    s = ack.sent('4 same', before)
    assert s.ack == '4:=' and ack.outcome(s, {'status': before, 'learner': {'alive': True}}) \
        is None
    taken = {**before, 'accepted': 4, 'ack': '4:='}
    assert ack.outcome(s, {'status': taken})[0] == ack.TAKEN
    refused = {**before, 'rejected': 2, 'last': "rejected answer '4 same': no equal answers"}
    assert ack.outcome(s, {'status': refused}) == (
        ack.REFUSED, "the learner refused it: rejected answer '4 same': no equal answers")
    other = {**before, 'rejected': 2, 'last': "rejected answer '9 A': stale"}
    assert ack.outcome(s, {'status': other}) is None          # someone else's refusal
    assert ack.outcome(s, {'status': before, 'learner': {'alive': False, 'reason': 'gone'}}
                       )[0] == ack.GONE
    assert ack.outcome(s, {'status': {**before, 'instance': 'i2'}})[0] == ack.GONE
    st = ConsoleState()
    st.update(status=before, learner={'alive': True})
    threading.Timer(0.1, lambda: st.update(status=taken)).start()
    assert ack.wait_outcome(st, s, timeout=5)[0] == ack.TAKEN
    kind, message = ack.wait_outcome(st, ack.sent('5 B', taken), timeout=0.2)
    assert kind == ack.UNANSWERED and 'not acknowledged' in message


def test_presence_says_gone_when_liveliness_lapses_or_heartbeats_stop():
    from pref_learning_ros.nodes.liveness import Presence
    p = Presence(stale_s=5.0)
    assert p.alive(0.0) is None
    p.liveliness(1)
    p.status(0.0)
    assert p.alive(1.0) is True
    p.liveliness(0)                                           # killed: the lease lapsed
    assert p.alive(1.1) is False and 'has stopped' in p.reason
    p.liveliness(1)                                           # restarted
    p.status(2.0)
    assert p.alive(2.0) is True and p.reason == ''
    assert p.alive(7.5) is False and 'not reported for 6 s' in p.reason   # stuck
    q = Presence(stale_s=5.0)                                 # a learner without a lease
    q.status(0.0)
    assert q.alive(4.0) is True and q.alive(5.5) is False


def test_about_the_same_follows_the_learner_status():
    # issue 22: the button stayed hidden because nothing said the learner takes 'same'
    state = ConsoleState()
    view = ConsoleView(state, SCEN, 0)
    poses = np.array([[15.0, 15.0, 0.0], [45.0, 15.0, 0.0]])
    view.on_path('A', poses, None, 1.0)
    view.on_path('B', poses[::-1], None, 1.0)
    view.on_summary({'query_id': 1, 'iteration': 0, 'max_iterations': 3, 'stamp': 1.0,
                     'A': {'time': 10.0}, 'B': {'time': 30.0}})
    assert state.snapshot()[1]['query']['equal_answers'] is False
    view.on_status({'state': 'asking', 'iteration': 0, 'equal_answers': True})
    doc = state.snapshot()[1]
    assert doc['query']['equal_answers'] is True and check_answer(doc, 1, 'same') == '1 same'
    view.on_status({'state': 'asking', 'iteration': 0, 'equal_answers': False})
    with pytest.raises(AnswerRefused, match='about the same'):
        check_answer(state.snapshot()[1], 1, 'same')
