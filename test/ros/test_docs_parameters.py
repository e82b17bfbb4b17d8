"""
The parameter tables of the docs and the shipped parameter files say what the nodes declare.

One source for each fact: the nodes' ``declare_parameter`` calls (name, type, default, integer
range). ``docs/nodes.md`` (planner, learner, user_proxy) and ``docs/console.md`` (console) list
every declared parameter with its type and default; ``config/<node>.yaml`` ships exactly the
declared defaults. Change a parameter and these tests name the doc line to change.
"""

from __future__ import annotations

import pathlib
import re
from typing import Any

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILT_IN = {'use_sim_time', 'start_type_description_service'}
TYPES = {bool: 'bool', int: 'int', float: 'double', str: 'string',
         Parameter.Type.STRING_ARRAY: 'string[]', Parameter.Type.DOUBLE_ARRAY: 'double[]',
         Parameter.Type.INTEGER_ARRAY: 'int[]'}


@pytest.fixture
def declared(graph, monkeypatch):
    """Start each node once; return ``{node: {name: (default, integer range or None)}}``."""
    from pref_learning_ros.nodes.console_node import ConsoleNode
    from pref_learning_ros.nodes.learner_node import LearnerNode
    from pref_learning_ros.nodes.planner_node import PlannerNode
    from pref_learning_ros.nodes.user_proxy_node import UserProxyNode
    seen: dict[str, dict[str, tuple]] = {}
    original = Node.declare_parameter

    def spy(self, name, value=None, descriptor=None, ignore_override=False):
        if name not in BUILT_IN:
            ints = descriptor.integer_range if descriptor is not None else []
            rng = (ints[0].from_value, ints[0].to_value) if ints else None
            seen.setdefault(self.get_name(), {})[name] = (value, rng)
        return original(self, name, value, descriptor, ignore_override)

    monkeypatch.setattr(Node, 'declare_parameter', spy)
    for node in (PlannerNode, LearnerNode, UserProxyNode):
        graph.add(node)
    graph.add(ConsoleNode, parameter_overrides=[Parameter('port', value=0)])   # a free port
    return seen


def table_rows(page: str, heading: str) -> dict[str, tuple[str, ...]]:
    """Return ``{name: cells}`` of the Markdown table that follows ``heading`` on ``page``."""
    text = (ROOT / 'docs' / page).read_text()
    assert heading in text, f'docs/{page} has no {heading!r}'
    lines = text.split(heading, 1)[1].lstrip('\n').splitlines()
    rows: dict[str, tuple[str, ...]] = {}
    started = False
    for line in lines:
        if not line.startswith('|'):
            if started:
                break
            continue
        started = True
        cells = tuple(c.strip() for c in line.strip().strip('|').split('|'))
        names = re.findall(r'`([a-z_]+)`', cells[0])
        if not names:
            continue                      # the header and the rule
        defaults = [d.strip() for d in cells[2 if len(cells) > 4 else 1].split(',')]
        for k, name in enumerate(names):
            default = defaults[k] if len(defaults) == len(names) else cells[2]
            rows[name] = (cells[1] if len(cells) > 4 else '', default, *cells[3:])
    return rows


def doc_default(cell: str) -> Any:
    """Read a default cell: ``'mobile-s'``, ``0``, ``''``, ``unset``, ``scenario (200)``."""
    cell = cell.strip().strip('`')
    match = re.fullmatch(r'scenario \((.+)\)', cell)
    cell = match.group(1) if match else cell
    if cell in ("''", '""'):
        return ''
    if cell in ('true', 'false'):
        return cell == 'true'
    if cell == 'unset':
        return 'unset'
    if cell.startswith('['):
        return yaml.safe_load(cell)
    try:
        return int(cell)
    except ValueError:
        pass
    try:
        return float(cell)
    except ValueError:
        return cell


def same_value(declared: Any, got: Any) -> bool:
    """Say whether a value read from a doc or a parameter file is the declared default."""
    if isinstance(declared, Parameter.Type):
        return got == 'unset'
    if isinstance(declared, bool) or isinstance(got, bool):
        return got is declared
    if isinstance(declared, (int, float)) and isinstance(got, (int, float)):
        return float(declared) == float(got)
    return got == declared


def same_default(declared: Any, cell: str) -> bool:
    return same_value(declared, doc_default(cell))


def int_range_in(cell: str, rng: tuple[int, int]) -> bool:
    cell = cell.replace('2^31-1', str(2**31 - 1))
    return f'{rng[0]}..{rng[1]}' in cell


TABLES = [('planner', 'nodes.md', '**planner** (`config/planner.yaml`)'),
          ('learner', 'nodes.md', '**learner** (`config/learner.yaml`)'),
          ('user_proxy', 'nodes.md', '**user_proxy** (`config/user_proxy.yaml`)'),
          ('console', 'console.md', '| parameter | default | meaning |')]


@pytest.mark.parametrize('node, page, heading', TABLES)
def test_every_declared_parameter_is_documented_with_type_and_default(
        declared, node, page, heading):
    rows = table_rows(page, heading)
    params = declared[node]
    assert set(rows) == set(params), (
        f'docs/{page} {node}: undocumented {sorted(set(params) - set(rows))}, '
        f'not declared {sorted(set(rows) - set(params))}')
    for name, (default, rng) in params.items():
        kind, cell, *rest = rows[name]
        if kind:
            want = (TYPES[type(default[0])] + '[]' if isinstance(default, list) else
                    TYPES[default if isinstance(default, Parameter.Type) else type(default)])
            assert kind == want, f'docs/{page} {node}.{name}: type {kind}, declared {want}'
        assert same_default(default, cell), \
            f'docs/{page} {node}.{name}: default {cell!r}, declared {default!r}'
        if rng is not None and rest and kind:
            assert int_range_in(rest[0], rng), \
                f'docs/{page} {node}.{name}: range {rest[0]!r}, declared {rng[0]}..{rng[1]}'


@pytest.mark.parametrize('node', ['planner', 'learner', 'user_proxy', 'console'])
def test_the_shipped_parameter_file_holds_exactly_the_declared_defaults(declared, node):
    doc = yaml.safe_load((ROOT / 'config' / f'{node}.yaml').read_text())
    shipped = doc[f'/**/{node}']['ros__parameters']
    params = declared[node]
    assert set(shipped) <= set(params), f'config/{node}.yaml: {set(shipped) - set(params)}'
    for name, value in shipped.items():
        assert same_value(params[name][0], value), \
            f'config/{node}.yaml ships {name}: {value!r}, the node declares {params[name][0]!r}'
    scalars = {n for n, (v, _) in params.items() if not isinstance(v, Parameter.Type)}
    assert scalars <= set(shipped), f'config/{node}.yaml lacks {sorted(scalars - set(shipped))}'


def test_the_learner_s_file_runs_the_documented_default_learner():
    """The launch file and ``--params-file config/learner.yaml`` run what README and --help say."""
    from pref_learning_ros.core.methods import DEFAULT_METHOD
    doc = yaml.safe_load((ROOT / 'config' / 'learner.yaml').read_text())
    assert doc['/**/learner']['ros__parameters']['method'] == DEFAULT_METHOD
