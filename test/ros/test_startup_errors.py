"""Start-up errors of the command line and the scenario file: one line, the documented code."""

from pref_learning_ros.environments.loading import _locate, read_scenario_data
from pref_learning_ros.nodes.common import EXIT_CODES
import pytest
from test_node_faults import _node
import yaml


@pytest.mark.parametrize('content, words', [
    (None, 'no such file'),                                  # a 16-line traceback, exit 1
    ('a: [unclosed\n', 'is not YAML (line 2)'),
    ('just some text\n', 'is not a parameters file'),         # rcl took it, silently
])
def test_a_bad_params_file_is_one_line_and_exit_3(tmp_path, content, words):
    path = tmp_path / 'p.yaml'
    if content is not None:
        path.write_text(content)
    rc, errors = _node('planner_node', params_file=str(path))
    assert rc == EXIT_CODES['parameter'], errors
    assert len(errors) == 1 and errors[0].startswith('planner_node: error: --params-file ')
    assert words in errors[0]


def test_a_malformed_scenario_file_names_the_file_and_the_key(tmp_path):
    doc = read_scenario_data(_locate('mobile-s'))
    doc['grid'] = 5
    path = tmp_path / 'broken.yaml'
    path.write_text(yaml.safe_dump(doc))
    rc, errors = _node('planner_node', f'scenario:={path}')
    assert rc == EXIT_CODES['scenario'], errors
    assert len(errors) == 1 and f"{path}: key 'grid' is malformed" in errors[0]
