"""The shipped params files load into the nodes, also under a namespace (`/**/` keys)."""

from pathlib import Path

from pref_learning_ros.nodes.learner_node import LearnerNode
from pref_learning_ros.nodes.planner_node import PlannerNode
from pref_learning_ros.nodes.user_proxy_node import UserProxyNode
import pytest
import yaml


CONFIG = Path(__file__).resolve().parents[2] / 'config'


@pytest.mark.parametrize('node, file, changes', [
    (PlannerNode, 'planner.yaml', {'start_goal_pair': 2}),
    (LearnerNode, 'learner.yaml', {'max_iterations': 7, 'stop_threshold': 0.01}),
    (UserProxyNode, 'user_proxy.yaml', {'user_model': 'pstep', 'temperature': 2.5}),
])
def test_params_file_applies_under_a_namespace(graph, tmp_path, node, file, changes):
    doc = yaml.safe_load((CONFIG / file).read_text())
    (key,) = doc
    assert key.startswith('/**/')
    shipped = doc[key]['ros__parameters']
    doc[key]['ros__parameters'] = {**shipped, **changes}
    params = tmp_path / file
    params.write_text(yaml.safe_dump(doc))
    n = graph.add(node, cli_args=['--ros-args', '--params-file', str(params),
                                  '-r', '__ns:=/robot1'])
    assert n.get_namespace() == '/robot1'
    for name, value in {**shipped, **changes}.items():
        assert n.get_parameter(name).value == value, name


@pytest.mark.parametrize('namespace', ['/robot1', '/'])
def test_the_nav2_filter_snippet_reaches_its_nodes_in_any_namespace(graph, namespace):
    """The costmap_filter_info_server and its lifecycle manager get the snippet's values."""
    from rclpy.node import Node
    doc = yaml.safe_load((CONFIG / 'nav2_preference_filter.yaml').read_text())
    args = ['--ros-args', '--params-file', str(CONFIG / 'nav2_preference_filter.yaml'),
            '-r', f'__ns:={namespace}', '-p', 'use_sim_time:=true']
    for name in ('costmap_filter_info_server', 'lifecycle_manager_filters'):
        n = graph.add(Node, node_name=name, cli_args=args,
                      automatically_declare_parameters_from_overrides=True)
        assert n.get_fully_qualified_name() == f'{namespace.rstrip("/")}/{name}'
        for key, value in doc[f'/**/{name}']['ros__parameters'].items():
            assert n.get_parameter(key).value == value, (name, key)
        assert n.get_parameter('use_sim_time').value is True      # the launch's, not the file's
