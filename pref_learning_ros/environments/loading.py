"""
Scenario files: find them, read them, resolve ``extends:``, and hand each to its environment.

A scenario file is YAML (or JSON) holding one mapping. Its ``environment:`` key (default
``lattice``) picks the loader in ``LOADERS``; every problem is a ``ScenarioError`` naming the
file and the offending key. The format is documented in ``docs/scenarios.md``.

A file may start from another one and override only what differs::

    extends: driver               # a bundled name, or a path relative to this file
    name: driver-t1
    driver:
      human_x0: [0.0, 0.0, 1.5707963267948966, 0.41]

Mappings are merged key by key (recursively); any other value, lists included, replaces the
base's. ``extends`` chains are followed up to ``MAX_EXTENDS`` deep and loops are refused.

>>> from pref_learning_ros.environments import load_scenario
>>> load_scenario('mobile-s').feature_names[-1]
'time'
"""

from __future__ import annotations

import json
import os
from pathlib import Path as FsPath
from typing import Any, Callable, Mapping

from pref_learning_ros.environments.base import Scenario
from pref_learning_ros.environments.driver.scenario import driver_scenario_from_dict
from pref_learning_ros.environments.key_trace import MALFORMED, named_failure
from pref_learning_ros.environments.lattice.scenario import lattice_scenario_from_dict
from pref_learning_ros.environments.map.loader import map_scenario_from_dict
from pref_learning_ros.errors import ScenarioError

__all__ = ['bundled_scenarios', 'load_scenario', 'LOADERS', 'read_scenario_data',
           'scenario_dirs', 'scenario_from_dict']

#: ``environment:`` value -> loader of a checked mapping (``(data, source) -> Scenario``).
LOADERS: dict[str, Callable[[Mapping[str, Any], str], Scenario]] = {
    'lattice': lattice_scenario_from_dict,
    'driver': driver_scenario_from_dict,
    'map': map_scenario_from_dict,
}
MAX_EXTENDS = 8


def scenario_dirs() -> list[FsPath]:
    """Folders searched for bundled scenarios: ``$PREF_LEARNING_SCENARIOS``, source, share/."""
    here = FsPath(__file__).resolve().parent
    dirs = [here.parent.parent / 'config' / 'scenarios']
    env = os.environ.get('PREF_LEARNING_SCENARIOS')
    if env:
        dirs.insert(0, FsPath(env))
    try:  # an installed ROS package keeps its config under share/
        from importlib import metadata
        dist = metadata.distribution('pref_learning_ros')
        dirs.append(FsPath(str(dist.locate_file(''))) / 'share' / 'pref_learning_ros' /
                    'config' / 'scenarios')
    except Exception:  # noqa: BLE001 - not installed, or no metadata: source tree only
        pass
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            dirs.append(FsPath(prefix) / 'share' / 'pref_learning_ros' / 'config' / 'scenarios')
    return dirs


def bundled_scenarios() -> list[str]:
    """Names of the bundled scenarios (the file stems in ``scenario_dirs()``)."""
    names: set[str] = set()
    for d in scenario_dirs():
        if d.is_dir():
            names.update(p.stem for p in d.glob('*.yaml'))
    return sorted(names)


def _locate(name_or_path: str | os.PathLike, relative_to: FsPath | None = None) -> FsPath:
    text = str(name_or_path)
    path = FsPath(text)
    if path.suffix or os.sep in text or (os.altsep and os.altsep in text):
        if relative_to is not None and not path.is_absolute():
            path = relative_to / path
        if not path.is_file():
            raise ScenarioError(f'scenario file {str(path)!r} does not exist')
        return path
    for d in scenario_dirs():
        if (d / f'{text}.yaml').is_file():
            return d / f'{text}.yaml'
    raise ScenarioError(f'unknown scenario {text!r}; bundled scenarios: '
                        f"{', '.join(bundled_scenarios()) or 'none found'}")


def _parse(path: FsPath) -> Any:
    try:
        raw = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f'{path}: cannot read: {exc}') from None
    try:
        if path.suffix == '.json':
            return json.loads(raw)
        import yaml  # PyYAML: needed only to read YAML files
        return yaml.safe_load(raw)
    except Exception as exc:  # noqa: BLE001 - any parse failure is a malformed file
        raise ScenarioError(f'{path}: cannot parse: {exc}') from None


def merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """
    Return ``base`` updated by ``override``: mappings merged recursively, the rest replaced.

    >>> merge({'a': {'x': 1, 'y': 2}, 'b': [1]}, {'a': {'y': 3}, 'b': [2]})
    {'a': {'x': 1, 'y': 3}, 'b': [2]}
    """
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def read_scenario_data(path: FsPath, _chain: tuple[FsPath, ...] = ()) -> dict[str, Any]:
    """Read one scenario file into a mapping with every ``extends:`` resolved."""
    path = path.resolve()
    if path in _chain:
        names = ' -> '.join(str(p.name) for p in (*_chain, path))
        raise ScenarioError(f'{path}: extends loops back on itself ({names})')
    if len(_chain) >= MAX_EXTENDS:
        raise ScenarioError(f'{path}: extends is nested more than {MAX_EXTENDS} deep')
    data = _parse(path)
    if not isinstance(data, Mapping):
        raise ScenarioError(f'{path}: a scenario file must hold a mapping at the top level')
    if 'extends' not in data:
        return dict(data)
    parent = data['extends']
    if not isinstance(parent, str) or not parent.strip():
        raise ScenarioError(f'{path}: extends must be a scenario name or a file path, got '
                            f'{parent!r}')
    try:
        base_path = _locate(parent.strip(), relative_to=path.parent)
    except ScenarioError as exc:
        raise ScenarioError(f'{path}: extends: {exc}') from None
    base = read_scenario_data(base_path, (*_chain, path))
    base.pop('extends', None)
    return merge(base, {k: v for k, v in data.items() if k != 'extends'})


def scenario_from_dict(data: Any, source: str = '<dict>') -> Scenario:
    """Check a parsed scenario mapping and build its scenario, dispatching on ``environment``."""
    if not isinstance(data, Mapping):
        raise ScenarioError(f'{source}: a scenario file must hold a mapping at the top level')
    if 'extends' in data:
        raise ScenarioError(f'{source}: extends is resolved when a file is read; '
                            'pass a mapping without it')
    env = data.get('environment', 'lattice')
    loader = LOADERS.get(env) if isinstance(env, str) else None
    if loader is None:
        raise ScenarioError(f'{source}: environment {env!r} is not supported (known: '
                            f"{', '.join(sorted(LOADERS))})")
    try:
        return loader(data, source)
    except ScenarioError:
        raise
    except MALFORMED as exc:      # a value of a type the loader did not check: name its key
        raise named_failure(loader, data, source, exc) from None


def load_scenario(name_or_path: str | os.PathLike) -> Scenario:
    """Load a bundled scenario by name (``mobile-s``) or any scenario file by path."""
    path = _locate(name_or_path)
    return scenario_from_dict(read_scenario_data(path), source=str(path))
