"""Hostile input to the adapters (F1-F9 of issue 11): every case is a clear ValueError."""

import math
import time

from geometry_msgs.msg import Pose, PoseStamped
import msg_adapters as ma
from msg_adapters import limits
import msg_adapters.nav as nav
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
from pref_learning_ros.environments import load_scenario
import pytest
from std_msgs.msg import Float64MultiArray, String
import yaml

SCEN = load_scenario('mobile-s')
NAMES = SCEN.feature_names


def _reply(n=2):
    w = SCEN.weight_space.sample(np.random.default_rng(0), n)
    return ma.encode_reply('r.1', '/planner', NAMES, SCEN.planner(0).optimal_paths(w))


# -- F1, F9: the answer grammar ----------------------------------------------------------------
@pytest.mark.parametrize('n', [5_000, 20_000, 60_000])
def test_f1_long_answers_are_refused_by_the_length_cap_before_any_parsing(n):
    with pytest.raises(ValueError, match=f'at most {limits.MAX_ANSWER_CHARS} characters'):
        ma.parse_answer('1' + ' ' * n + 'x')


@pytest.mark.parametrize('code', [c for c in range(32) if chr(c) not in '\t\n\r'] + [127, 133])
def test_control_characters_inside_an_answer_are_refused(code):
    with pytest.raises(ValueError, match='control character'):
        ma.parse_answer(f'A{chr(code)}junk')


def test_surrounding_whitespace_is_allowed_but_not_inner_controls():
    assert ma.parse_answer('\t3 B\r\n') == (3, 1)
    with pytest.raises(ValueError, match='control character'):
        ma.parse_answer('3\tB')


def test_answer_word_and_id_are_structured():
    a = ma.parse_answer('12:same')
    assert (a.query_id, a.choice, a.word, a.is_undo) == (12, 2, 'same', False)
    u = ma.parse_answer('undo')
    assert (u.query_id, u.choice, u.word, u.is_undo) == (None, None, 'undo', True)
    assert ma.CHOICE_OF_WORD == {'A': 0, 'B': 1, 'same': 2}


def test_a_bad_history_entry_is_named():
    assert ma.parse_history(['1:A', '2 b']) == [(1, 0), (2, 1)]
    with pytest.raises(ma.HistoryError, match='history entry 2 of 3'):
        ma.parse_history(['1:A', 'x', '3:B'])


# -- F2: planner replies and requests ----------------------------------------------------------
def test_f2_a_reply_whose_width_disagrees_with_its_labels_is_refused():
    msg = _reply()
    n, d, m = msg.layout.dim[0].size, len(NAMES), msg.layout.dim[3].size
    msg.layout.dim[1].size = 1                      # the right names, a forged width
    msg.layout.dim[1].stride = 1
    msg.data = list(msg.data[:n]) + list(msg.data[n * d:])
    assert len(msg.data) == n * 1 + n + 4 * m      # consistent with the forged width
    with pytest.raises(ValueError, match='features'):
        ma.decode_reply(msg, NAMES)


@pytest.mark.parametrize('dim, size', [(0, 2**31), (1, 2**31), (3, 2**31), (0, 10**6)])
def test_reply_sizes_beyond_the_caps_are_refused_before_reading_data(dim, size):
    msg = _reply()
    msg.layout.dim[dim].size = size
    with pytest.raises(ValueError, match='at most|layout'):
        ma.decode_reply(msg, NAMES)


def test_reply_labels_are_capped_and_control_free():
    msg = _reply()
    msg.layout.dim[0].label = 'reply r.1 /planner' + ' ' * limits.MAX_LABEL_CHARS
    with pytest.raises(ValueError, match='characters long'):
        ma.decode_reply(msg, NAMES)
    msg = _reply()
    msg.layout.dim[0].label = 'reply r.1\x00 /planner'
    with pytest.raises(ValueError, match='control character'):
        ma.decode_reply(msg, NAMES)
    err = ma.encode_error('r.1', '/planner', 'line one\nline two' + 'x' * 1000)
    back = ma.decode_reply(err)
    assert '\n' not in back.error and len(back.error) <= 300


def test_f8_a_request_above_the_row_cap_is_refused_with_its_id():
    w = np.ones((30, len(NAMES)))
    msg = ma.encode_request('big.1', w, NAMES)
    assert ma.request_label_id(msg) == 'big.1'
    with pytest.raises(ValueError, match='request rows is 30, at most 20'):
        ma.decode_request(msg, NAMES, max_rows=20)
    assert ma.decode_request(msg, NAMES, max_rows=30).weights.shape == (30, len(NAMES))


def test_matrix_caps():
    msg = ma.matrix_to_msg(np.ones((1, 3)), ('a', 'b', 'c'), 'query 1')
    msg.layout.dim[0].size = 2**32 - 1
    with pytest.raises(ValueError, match='row count'):
        ma.msg_to_matrix(msg)
    wide = Float64MultiArray(data=[1.0] * (limits.MAX_FEATURES + 1))
    with pytest.raises(ValueError, match='row width'):
        ma.msg_to_matrix(wide)
    msg = ma.matrix_to_msg(np.ones((1, 3)), ('a', 'b', 'c'), 'query 1')
    msg.layout.dim[1].label = 'a,b\x07,c'
    with pytest.raises(ValueError, match='control character'):
        ma.msg_to_matrix(msg)


# -- F3, F5, F6: summaries, labels, maps, paths ----------------------------------------------
@pytest.mark.parametrize('tag', ['query \u00b2', 'query ' + '9' * 5000, 'query -1', 'query',
                                 'query 1 2', 'query  1', 'reply 1'])
def test_f3_query_labels_with_odd_digits_are_refused(tag):
    with pytest.raises(ValueError, match="'query <id>'"):
        ma.query_id_of(tag)


def test_query_label_reads_its_id():
    assert ma.query_id_of('query 17') == 17


@pytest.mark.parametrize('text, match', [
    ('[' * 5000, 'nests deeper'),
    ('{' * 9 + '}' * 9, 'nests deeper'),
    ('query_id: 3\nstamp: abc\n', 'stamp must be a number'),
    ('query_id: 3\nstamp: [1]\n', 'stamp must be a number'),
    ('{query_id: null}', 'state: done'),
    ('query_id: true', 'integer'),
    ('query_id: -2', 'integer'),
    ('query_id: 1.5', 'integer'),
    ('x' * (limits.MAX_SUMMARY_CHARS + 1), 'characters long'),
    ('query_id: 1\x00', 'control character'),
    ('query_id: [1, 2', 'not YAML'),
    ('- 1\n- 2\n', 'mapping'),
])
def test_f5_f6_hostile_summaries_are_refused(text, match):
    with pytest.raises(ValueError, match=match):
        ma.parse_summary(String(data=text))


def test_a_done_summary_still_parses():
    doc = ma.parse_summary(String(data='query_id: null\nstate: done\nreason: budget\n'))
    assert doc['query_id'] is None and doc['state'] == 'done'


def test_summary_agrees_only_with_its_own_features():
    f = np.array([[0.0, 30.0, 500.0], [30.0, 30.0, 560.0]])
    names = ('a', 'b', 'time')
    doc = ma.parse_summary(ma.query_summary(4, 1, 10, names, f[0], f[1]))
    assert ma.summary_agrees(doc, names, f)
    assert not ma.summary_agrees(doc, names, f[::-1])
    assert not ma.summary_agrees(doc, names, f + 1.0)


@pytest.mark.parametrize('w, h, res', [(0, 0, 1.0), (0, 5, 1.0), (3, 3, 0.0),
                                       (3, 3, float('inf')), (3, 3, float('nan'))])
def test_f5_empty_or_unscaled_maps_are_refused(w, h, res):
    msg = OccupancyGrid()
    msg.info.width, msg.info.height, msg.info.resolution = w, h, res
    msg.data = [0] * (w * h)
    with pytest.raises(ValueError, match='grid'):
        ma.msg_to_grid(msg)


def test_path_pose_cap(monkeypatch):
    monkeypatch.setattr('msg_adapters.paths.MAX_PATH_POSES', 3)
    msg = PathMsg(poses=[PoseStamped() for _ in range(4)])
    with pytest.raises(ValueError, match='path poses is 4, at most 3'):
        ma.msg_to_poses(msg)
    msg.poses = msg.poses[:3]
    assert ma.msg_to_poses(msg)[0].shape == (3, 3)


# -- hints and status text ---------------------------------------------------------------------
def test_rejection_hint_names_the_open_query_and_invites_nothing_after_done():
    hint = ma.rejection_hint('/query/answer', 7)
    assert '"{data: 7 A}"' in hint and 'query 7' in hint
    assert '{data: A}' not in hint
    done = ma.rejection_hint('/query/answer', None)
    assert 'finished' in done and 'ros2 topic pub' not in done


def test_status_prints_omega_not_an_escape():
    msg = ma.status_line({'last': 'Ω built: 3 weights'})
    assert '\\u03A9' not in msg.data and 'Ω' in msg.data
    assert yaml.safe_load(msg.data)['last'] == 'Ω built: 3 weights'


def test_check_text_and_nesting_helpers():
    assert limits.read_yaml('{a: [1, {b: 2}]}', 'x', 100, max_depth=3) == {'a': [1, {'b': 2}]}
    with pytest.raises(ValueError, match='nests deeper than 2 levels'):
        limits.read_yaml('{a: [1, {b: 2}]}', 'x', 100, max_depth=2)
    assert limits.check_text('a\nb', 'x', 5, multiline=True) == 'a\nb'
    with pytest.raises(ValueError, match='control character'):
        limits.check_text('a\nb', 'x', 5)
    with pytest.raises(ValueError, match='must be text'):
        limits.check_text(b'a', 'x', 5)


def test_an_empty_path_clears_a_latched_view():
    msg = ma.empty_path(frame_id='map')
    assert msg.poses == [] and msg.header.frame_id == 'map'
    poses, times = ma.msg_to_poses(msg)
    assert poses.shape == (0, 3) and times is None


def test_negative_layout_sizes_are_refused():
    # this rosidl build does not range-check uint32 fields in Python: the adapters do
    msg = ma.matrix_to_msg(np.ones((1, 3)), ('a', 'b', 'c'), 'query 1')
    msg.layout.dim[0].size = -1
    with pytest.raises(ValueError, match='row count is -1'):
        ma.msg_to_matrix(msg)


# -- hostile YAML on query/status and query/summary (issue 22) --------------------------------
@pytest.mark.parametrize('text, reason', [
    ('{iteration: .inf}', 'non-finite'), ('{open_regret: .nan}', 'non-finite'),
    ('{iteration: 1.0e+400}', 'non-finite'), ('{iteration: 1e999}', 'must be an integer'),
    ('{iteration: ' + '9' * 30 + '}', 'beyond'), ('{iteration: ' + '9' * 5000 + '}', 'limit'),
    ('{iteration: -1}', 'not in 0..'), ('{iteration: [1]}', 'must be an integer'),
    ('[' * 20000, 'nests deeper than 8'), ('{' * 20000, 'nests deeper than 8'),
    ('a: &a [x, x]\nb: [*a, *a]', 'aliases'), ('{reason: 2001-01-01}', 'date'),
    ('{1: 2}', 'not text'), ('[1, 2]', 'mapping'), ('x' * 300_000, 'characters long'),
])
def test_hostile_status_lines_are_refused_in_bounded_time(text, reason):
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=reason):
        ma.parse_status(String(data=text))
    assert time.perf_counter() - t0 < 0.2          # '[' * 20000 took 0.7 s in PyYAML's scanner


@pytest.mark.parametrize('text, reason', [
    ('{query_id: null, state: done, iterations: .inf}', 'non-finite'),
    ('{query_id: null, state: done, iterations: 99999999999999999999}', 'beyond'),
    ('{query_id: 1, iteration: -2}', 'not in 0..'), ('{query_id: 1, A: {t: .inf}}', 'non-finite'),
])
def test_hostile_summaries_are_refused(text, reason):
    with pytest.raises(ValueError, match=reason):
        ma.parse_summary(String(data=text))


def test_a_real_status_line_reads_back():
    line = ma.status_line({'state': 'asking', 'iteration': 3, 'open_regret': 0.25,
                           'last': "rejected answer '[[[[[[[[[[[[': cannot read", 'ack': None})
    assert ma.parse_status(line)['last'].startswith("rejected answer '[[[[")


def _pose(x=1.0, y=2.0, q=(0.0, 0.0, 0.0, 1.0)):
    p = Pose()
    p.position.x, p.position.y = x, y
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = q
    return p


@pytest.mark.parametrize('pose, reason', [
    (_pose(x=math.inf), 'non-finite'), (_pose(y=math.nan), 'non-finite'),
    (_pose(x=1e308), 'at most'), (_pose(y=-2e7), 'at most'),
    (_pose(q=(0.0, 0.0, 0.0, 0.0)), 'unit quaternion'),
    (_pose(q=(0.0, 0.0, 1e308, 1e308)), 'unit quaternion'),
    (_pose(q=(0.0, 0.0, math.nan, 1.0)), 'unit quaternion'),
    (_pose(q=(0.0, 0.0, 0.5, 0.5)), 'length 0.7071'),
])
def test_hostile_poses_are_refused_before_they_become_cells(pose, reason):
    with pytest.raises(ValueError, match=reason):
        nav.pose_xy_yaw(pose, 'goal pose')


def test_a_map_with_a_huge_origin_or_resolution_is_refused():
    msg = nav.gridmap_to_msg(np.zeros((3, 3)), nav.GridMap(np.zeros((3, 3), np.int8), 0.05),
                             'map')
    msg.info.origin.position.x = 1e300
    with pytest.raises(ValueError, match='map origin lies'):
        nav.occupancy_to_gridmap(msg)
    msg.info.origin.position.x, msg.info.resolution = 0.0, 1e-30
    with pytest.raises(ValueError, match='resolution must lie'):
        nav.occupancy_to_gridmap(msg)
