"""
Name the key of a scenario file that made a loader fail with something else than ScenarioError.

The loaders check what they know to check and raise ``ScenarioError`` naming the key. A value
of a type they did not expect (``grid: 5``, ``learning: [1]``) can still end in a bare
``TypeError`` deep inside; ``named_failure`` re-runs the loader on a copy of the data that
records every key read, and says the last one: the value that was being read when it failed.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

from pref_learning_ros.errors import ScenarioError

# what a loader raises on a value of an unexpected type or shape
MALFORMED = (TypeError, ValueError, KeyError, AttributeError, IndexError, OverflowError)


class _Tracked(dict):
    """A dict that appends the key path of every item read to ``trail``."""

    def __init__(self, data: Mapping[str, Any], path: tuple, trail: list) -> None:
        super().__init__(data)
        self._path, self._trail = path, trail

    def _wrap(self, key: Any, value: Any) -> Any:
        path = (*self._path, key)
        self._trail.append(path)
        if isinstance(value, Mapping):
            return _Tracked(value, path, self._trail)
        if isinstance(value, list):
            return [_Tracked(v, (*path, k), self._trail) if isinstance(v, Mapping) else v
                    for k, v in enumerate(value)]
        return value

    def __getitem__(self, key: Any) -> Any:
        return self._wrap(key, super().__getitem__(key))

    def get(self, key: Any, default: Any = None) -> Any:
        return self._wrap(key, super().get(key, default))

    def items(self) -> Any:
        return [(k, self[k]) for k in self.keys()]

    def values(self) -> Any:
        return [self[k] for k in self.keys()]


def named_failure(loader: Callable[[Mapping[str, Any], str], Any], data: Mapping[str, Any],
                  source: str, exc: BaseException) -> ScenarioError:
    """Return a ``ScenarioError`` naming ``source``, the key last read and what went wrong."""
    trail: list = []
    try:
        loader(_Tracked(data, (), trail), source)
    except Exception:  # noqa: B902 - the same failure again, now with its trail
        pass
    what = ' '.join(str(exc).split())[:200] or type(exc).__name__
    if not trail:
        return ScenarioError(f'{source}: malformed scenario ({type(exc).__name__}: {what})')
    key = '.'.join(str(k) for k in trail[-1])
    return ScenarioError(f'{source}: key {key!r} is malformed ({type(exc).__name__}: {what})')
