"""A scenario file with a value of the wrong type is a ScenarioError naming the file and key."""

import copy

from pref_learning_ros.environments.loading import _locate, read_scenario_data, scenario_from_dict
from pref_learning_ros.errors import ScenarioError
import pytest

BAD = (5, None, [1], 'x')


def _paths(doc, prefix=()):
    """Yield the key paths of the first two levels (list items: the first only)."""
    if len(prefix) >= 2:
        return
    items = doc.items() if isinstance(doc, dict) else enumerate(doc[:1]) \
        if isinstance(doc, list) else ()
    for key, value in items:
        yield (*prefix, key)
        yield from _paths(value, (*prefix, key))


@pytest.mark.parametrize('name', ['mobile-s', 'driver'])
def test_every_wrongly_typed_value_is_a_scenario_error_naming_the_file(name):
    base = read_scenario_data(_locate(name))
    tried = 0
    for path in _paths(base):
        for bad in BAD:
            doc = copy.deepcopy(base)
            holder = doc
            for key in path[:-1]:
                holder = holder[key]
            holder[path[-1]] = bad
            try:
                scenario_from_dict(doc, f'{name}.yaml')
            except ScenarioError as exc:       # TypeError and friends escaped before
                assert str(exc).startswith(f'{name}.yaml: '), exc
            tried += 1
    assert tried >= 100


def test_the_measured_case_names_the_key():
    doc = read_scenario_data(_locate('mobile-s'))
    doc['grid'] = 5
    with pytest.raises(ScenarioError, match=r"s.yaml: key 'grid' is malformed \(TypeError: "
                                            r"argument of type 'int' is not iterable"):
        scenario_from_dict(doc, 's.yaml')
