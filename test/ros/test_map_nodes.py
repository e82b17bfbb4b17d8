"""Map scenarios over ROS: a map_server-like map and zone mask in, goal_pose, mask and markers."""

import importlib.util
from pathlib import Path as FsPath

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
import msg_adapters.nav as nav
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
from pref_learning_ros.environments import load_scenario
from pref_learning_ros.environments.map.mapfile import GridMap
from pref_learning_ros.environments.map.mask import MASK_MAX
from pref_learning_ros.nodes.common import LATCHED
from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from probe import Probe
import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray
import yaml

ORIGIN = (-1.0, 0.5, 0.0)


def _map_helpers():
    """Load ``test/map_helpers.py`` (one folder up, not on this folder's import path)."""
    spec = importlib.util.spec_from_file_location(
        'map_helpers', FsPath(__file__).resolve().parent.parent / 'map_helpers.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


write_map, warehouse_pixels = _map_helpers().write_map, _map_helpers().warehouse_pixels


def scenario_file(tmp_path) -> FsPath:
    write_map(tmp_path, 'map', warehouse_pixels(61, 41), origin=ORIGIN)
    zones = np.zeros((41, 61), np.uint8)
    zones[1:20, 1:14] = 10
    zones[22:40, 23:60] = 20
    write_map(tmp_path, 'zones', zones, origin=ORIGIN, mode='raw')
    doc = {'name': 'tiny-map', 'environment': 'map', 'map': 'map.yaml',
           'zones': {'mask': 'zones.yaml', 'values': {10: 'west', 20: 'east'}},
           'planning': {'planning_resolution': 0.1, 'robot_radius': 0.08, 'headings': 8,
                        'speed': 0.5, 'rotation_time': 1.0, 'path_spacing': 0.05},
           'start_goal_pairs': [{'start': [-0.7, 0.8, 0.0], 'goal': [1.7, 2.3]}],
           'learning': {'bank_size': 24, 'p': 0.85}}
    path = tmp_path / 'tiny.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def _status(probe, topic):
    msg = probe.last(topic)
    return yaml.safe_load(msg.data) if msg is not None else {}


def _events(probe, topic, event):
    return [d for d in (yaml.safe_load(m.data) for m in probe.got[topic])
            if d.get('event') == event]


def _pose(cls, x, y, frame='map'):
    msg = cls()
    msg.header.frame_id = frame
    pose = msg.pose.pose if cls is PoseWithCovarianceStamped else msg.pose
    pose.position.x, pose.position.y = float(x), float(y)
    pose.orientation.w = 1.0
    return msg


@pytest.fixture
def session(graph, tmp_path):
    path = scenario_file(tmp_path)
    scen = load_scenario(path)
    served = graph.add(Probe, topics={}, name='map_server')
    map_pub = served.publisher('map', OccupancyGrid, LATCHED)
    mask_pub = served.publisher('zone_mask', OccupancyGrid, LATCHED)
    live = scen.grid.values.copy()
    live[30, 5:12] = 100                             # the live map has one more obstacle
    map_pub.publish(nav.gridmap_to_msg(live, scen.grid, 'map'))
    zone_values = np.where(scen.zone_of == 0, 10, np.where(scen.zone_of == 1, 20, 0))
    mask_pub.publish(nav.gridmap_to_msg(zone_values, scen.grid, 'map'))
    params = [Parameter('scenario', value=str(path))]
    graph.add(PlannerNode, parameter_overrides=params)
    learner = graph.add(LearnerNode, parameter_overrides=params + [
        Parameter('max_iterations', value=6)])
    probe = graph.add(Probe, topics={'planner/status': String, 'query/status': String,
                                     'query/path_a': PathMsg, 'preferred_plan': PathMsg})
    assert graph.spin_until(lambda: _events(probe, 'planner/status', 'map'), timeout=20)
    assert graph.spin_until(lambda: _status(probe, 'query/status').get('state') == 'asking',
                            timeout=30)
    # the learner takes the latched map and mask on its own time: once both are in, a test's
    # own input is the last event on its status (else a late 'map ...' note can follow it)
    inputs = learner.nav.map_input
    assert graph.spin_until(lambda: inputs.live and inputs._mask is not None, timeout=30)
    graph.spin_for(0.3)
    return graph, scen, served, probe, learner, map_pub


def test_map_goal_pose_mask_and_markers(session):
    graph, scen, served, probe, learner, _ = session
    assert 'map 61x41' in _events(probe, 'planner/status', 'map')[-1]['map']
    planner = next(n for n in graph.nodes if isinstance(n, PlannerNode))
    assert planner.scenario.grid.values[30, 8] == 100 and scen.grid.values[30, 8] == 0
    goal = served.publisher('goal_pose', PoseStamped)
    assert graph.spin_until(lambda: goal.get_subscription_count() > 0)
    before = len(probe.got['query/path_a'])
    goal.publish(_pose(PoseStamped, 1.6, 0.8))
    assert graph.spin_until(lambda: 'new start-goal pair 1' in
                            _status(probe, 'query/status').get('last', ''), timeout=20)

    def ends_at_goal():
        end = probe.last('query/path_a').poses[-1].pose.position
        return np.hypot(end.x - 1.6, end.y - 0.8) < 0.1
    assert graph.spin_until(lambda: len(probe.got['query/path_a']) > before and ends_at_goal())
    answer = served.publisher('query/answer', String)
    assert graph.spin_until(lambda: answer.get_subscription_count() > 0)
    answer.publish(String(data='A'))
    assert graph.spin_until(lambda: 'on pair 1' in _status(probe, 'query/status').get('last', ''))
    assert learner.nav.contexts.answers[-1].context == 1
    assert type(learner.nav.contexts.learner) is type(learner.session.learner)   # lookahead
    n, q = len(learner.nav.contexts.answers), learner.nav.contexts.current.id
    answer.publish(String(data='same'))                # "about the same" on a robot pair too
    # a bare answer is acknowledged with the id of the query it answered, not as ':='
    assert graph.spin_until(lambda: f'accepted {q}:= on pair 1' in
                            _status(probe, 'query/status')['last'])
    answer.publish(String(data=f'{q} undo'))           # undo on the pair, not the file's session
    assert graph.spin_until(lambda: f'undid the answer to query {q} on pair 1' in
                            _status(probe, 'query/status')['last'])
    assert len(learner.nav.contexts.answers) == n and learner.nav.contexts.current.id == q
    late = graph.add(Probe, name='late', topics={'preference_mask': OccupancyGrid,
                                                 'markers': MarkerArray})
    assert graph.spin_until(lambda: late.got['preference_mask'] and late.got['markers'])
    mask = late.last('preference_mask')
    grid = nav.occupancy_to_gridmap(mask)
    assert grid.same_geometry(scen.grid)
    assert set(np.unique(grid.values)) <= {-1, *range(0, MASK_MAX + 1)}
    assert 0 in set(np.unique(grid.values))                  # the cheapest zone adds nothing
    assert grid.values[30, 8] == -1                          # the live map's extra obstacle
    markers = late.last('markers').markers
    assert markers[0].action == Marker.DELETEALL
    spaces = {m.ns for m in markers[1:]}
    assert spaces == {'zones', 'zone_labels', 'query', 'query_labels', 'start_goal'}
    labels = sorted(m.text for m in markers if m.ns == 'query_labels')
    assert labels == ['A', 'B']
    assert any(m.text.startswith('west ') for m in markers if m.ns == 'zone_labels')
    assert graph.spin_until(lambda: probe.got['preferred_plan'])
    plan = probe.last('preferred_plan')
    assert plan.header.frame_id == 'map' and len(plan.poses) > 20
    kept = len(learner.nav.contexts.answers)
    start = served.publisher('initialpose', PoseWithCovarianceStamped)
    assert graph.spin_until(lambda: start.get_subscription_count() > 0)
    start.publish(_pose(PoseWithCovarianceStamped, 0.3, 2.3))   # a new start: pair 2
    assert graph.spin_until(lambda: 'new start-goal pair 2' in
                            _status(probe, 'query/status').get('last', ''))
    assert f'{kept} answers kept' in _status(probe, 'query/status')['last']


@pytest.mark.parametrize('frame, x, y, reason', [
    ('odom', 1.6, 0.8, "frame 'odom'"),
    ('map', 9.0, 9.0, 'off the map'),
    ('map', -0.07, 1.78, 'inside an obstacle'),      # the block at image rows 8-21
])
def test_bad_poses_are_rejected_with_a_reason(session, frame, x, y, reason):
    graph, _, served, probe, learner, _ = session
    goal = served.publisher('goal_pose', PoseStamped)
    assert graph.spin_until(lambda: goal.get_subscription_count() > 0)
    goal.publish(_pose(PoseStamped, x, y, frame))
    assert graph.spin_until(lambda: reason in _status(probe, 'query/status').get('last', ''))
    assert learner.nav.contexts is None                     # nothing changed
    start = served.publisher('initialpose', PoseWithCovarianceStamped)
    assert graph.spin_until(lambda: start.get_subscription_count() > 0)
    start.publish(_pose(PoseWithCovarianceStamped, x, y, frame))
    assert graph.spin_until(lambda: 'rejected start pose' in
                            _status(probe, 'query/status').get('last', ''))


def test_bad_map_is_rejected_and_the_old_one_kept(session):
    graph, scen, served, probe, _, map_pub = session
    bad = nav.gridmap_to_msg(scen.grid.values, scen.grid, 'map')
    bad.data = bad.data[:-3]
    map_pub.publish(bad)
    assert graph.spin_until(lambda: _events(probe, 'planner/status', 'rejected'))
    st = _events(probe, 'planner/status', 'rejected')[-1]
    assert st['input'] == 'map' and 'keeping the previous map' in st['reason']


def test_an_mh_method_refuses_to_start_on_a_map(graph, tmp_path):
    params = [Parameter('scenario', value=str(scenario_file(tmp_path))),
              Parameter('method', value='entropy')]
    with pytest.raises(ValueError, match="method 'entropy' learns from MH samples"):
        graph.add(LearnerNode, parameter_overrides=params)


def test_a_cropped_live_map_is_taken_for_a_polygon_scenario(graph, tmp_path):
    """Polygons are metres: they are drawn again on a live map of another geometry."""
    path = scenario_file(tmp_path)
    doc = yaml.safe_load(path.read_text())
    doc['zones'] = {'polygons': [{'name': 'west', 'points': [[-0.9, 0.6], [-0.3, 0.6],
                                                             [-0.3, 1.4], [-0.9, 1.4]]}]}
    path.write_text(yaml.safe_dump(doc))
    scen = load_scenario(path)
    served = graph.add(Probe, topics={}, name='map_server')
    map_pub = served.publisher('map', OccupancyGrid, LATCHED)
    cropped = GridMap(scen.grid.values[:, :58].copy(), scen.grid.resolution, scen.grid.origin)
    map_pub.publish(nav.gridmap_to_msg(cropped.values, cropped, 'map'))
    planner = graph.add(PlannerNode, parameter_overrides=[Parameter('scenario', value=str(path))])
    probe = graph.add(Probe, topics={'planner/status': String})
    assert graph.spin_until(lambda: _events(probe, 'planner/status', 'map')
                            or _events(probe, 'planner/status', 'rejected'), timeout=20)
    assert not _events(probe, 'planner/status', 'rejected')   # no "serve a zone mask"
    assert 'map 58x41' in _events(probe, 'planner/status', 'map')[-1]['map']
    assert planner.scenario.zone_of.shape == (41, 58)
    assert (planner.scenario.zone_of == 0).sum() == (scen.zone_of == 0).sum()
