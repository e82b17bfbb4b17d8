"""
Callbacks that never kill a node, and start-up that fails in one line with its own exit code.

``guarded`` wraps a subscription or timer callback: an exception is caught, logged on one
line and reported on the node's status (through its ``_reject``), and the node keeps
spinning. ``startup_failure`` turns an exception raised while a node starts into the line
``<node>: error: ...`` and the exit code of ``EXIT_CODES``.
"""

from __future__ import annotations

import difflib
import functools
import math
import re
import time
from typing import Any, Callable, Iterable, Optional

from msg_adapters import HistoryError
from pref_learning_ros.core.journal import JournalError, SessionNameError
from pref_learning_ros.errors import ScenarioError
from rclpy.exceptions import ParameterException
import yaml

# exit codes of a node that cannot start (0: clean stop, 1 is left to Python itself)
EXIT_CODES = {
    'parameter': 3,        # a parameter of the wrong type or out of its range
    'unknown_parameter': 4,  # a parameter or params-file key no node declares
    'scenario': 5,         # the scenario name or file does not load
    'history': 6,          # the history to replay is not a list of answers
    'startup': 7,          # anything else that stops the node from starting
    'runtime': 8,          # an exception escaped the executor (a bug: callbacks are guarded)
    'journal': 9,          # the session journal is damaged, held by another learner or foreign
}


class StartupError(ValueError):
    """A node cannot start; ``kind`` is a key of ``EXIT_CODES``."""

    def __init__(self, message: str, kind: str = 'startup') -> None:
        super().__init__(message)
        self.kind = kind if kind in EXIT_CODES else 'startup'


def one_line(exc: BaseException, limit: int = 300) -> str:
    """Return ``exc`` as a single printable line: its type (unless a ValueError) and text."""
    text = ' '.join(str(exc).split()) or type(exc).__name__
    if not isinstance(exc, ValueError) or type(exc).__module__.startswith('rclpy'):
        text = f'{type(exc).__name__}: {text}'
    return text if len(text) <= limit else text[:limit - 3] + '...'


def exit_code_of(exc: BaseException) -> int:
    """Return the exit code that names what kind of start-up failure ``exc`` is."""
    if isinstance(exc, StartupError):
        return EXIT_CODES[exc.kind]
    if isinstance(exc, HistoryError):
        return EXIT_CODES['history']
    if isinstance(exc, ScenarioError):
        return EXIT_CODES['scenario']
    if isinstance(exc, JournalError) and not isinstance(exc, SessionNameError):
        return EXIT_CODES['journal']
    if isinstance(exc, (ParameterException, ValueError, TypeError)):
        return EXIT_CODES['parameter']
    return EXIT_CODES['startup']


def check_params_files(argv: Iterable[str]) -> None:
    """
    Raise ``StartupError`` (exit 3) for a ``--params-file`` that is missing or not parameters.

    rcl reports a missing or unparsable file as a traceback, and quietly takes a file that
    is valid YAML but no parameters file (plain text, a list): neither is a start.
    """
    argv = list(argv)
    for k, arg in enumerate(argv[:-1]):
        if arg != '--params-file':
            continue
        path = argv[k + 1]
        try:
            with open(path, encoding='utf-8') as f:
                doc = yaml.safe_load(f)
        except OSError as exc:
            raise StartupError(f'--params-file {path}: {exc.strerror.lower()}', 'parameter')
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            where = getattr(exc, 'problem_mark', None)
            line = f' (line {where.line + 1})' if where is not None else ''
            raise StartupError(f'--params-file {path} is not YAML{line}', 'parameter')
        if doc is None:
            continue
        if not _node_entries(doc):
            raise StartupError(f'--params-file {path} is not a parameters file (a mapping of '
                               'node names, each with ros__parameters)', 'parameter')


def _node_entries(doc: Any, depth: int = 0) -> bool:
    """Say whether ``doc`` maps node names (in namespaces) to ``ros__parameters``."""
    if not isinstance(doc, dict) or not doc or depth > 16:
        return False
    return all(isinstance(v, dict) and ('ros__parameters' in v or _node_entries(v, depth + 1))
               for v in doc.values())


def init_failure(exc: BaseException) -> str:
    """Say in one line why ``rclpy.init`` refused the command line, without rcl's locations."""
    text = re.sub(r',? at /\S+:\d+', '', ' '.join(str(exc).split()))
    text = text.replace('failed to initialize rcl: ', '').replace("Couldn't", 'cannot')
    return text[:300]


def report_fault(node: Any, what: str, exc: BaseException) -> None:
    """Log ``exc`` on one line, count it and put it on the node's status; never raise."""
    try:
        node.faults = getattr(node, 'faults', 0) + 1
        reason = one_line(exc)
        reject = getattr(node, '_reject', None)
        if callable(reject):
            reject(what, f'internal error, input dropped: {reason}')
        else:
            node.get_logger().error(f'{what}: internal error, input dropped: {reason}')
    except Exception:  # noqa: B902 - reporting must not become the fault that kills the node
        pass


def guarded(what: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """
    Decorate a node method used as a callback so that no exception escapes it.

    ``functools.wraps`` keeps the signature, so rclpy still sees whether the callback wants
    the message info (two parameters) or not.
    """
    def wrap(fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def inner(self: Any, *args: Any, **kwargs: Any) -> Any:
            try:
                return fn(self, *args, **kwargs)
            except Exception as exc:  # noqa: B902 - a callback must never kill the node
                report_fault(self, what, exc)
                return None
        return inner
    return wrap


class StatusPacer:
    """
    Publish a node's status at once, or, within a burst, at most once every ``interval`` s.

    A flood of junk made the learner publish a status line and log a warning per rejected
    message (about a millisecond each), so its answer queue filled faster than it drained and
    real answers queued behind the junk. Now the first rejection after a quiet spell is
    published and logged at once; the rest of a burst is counted, and one status with the
    latest counts (and one log line saying how many) follows ``interval`` s later.
    """

    def __init__(self, node: Any, publish: Callable[[], None], log: Callable[[str], None],
                 interval: float = 0.1) -> None:
        self._publish, self._log, self.interval = publish, log, interval
        self._t_last = -math.inf
        self.held, self._last = 0, ''        # rejections of this burst not yet on status
        self._timer = node.create_timer(interval, self._flush)
        self._timer.cancel()

    def request(self, text: str) -> None:
        """Report ``text`` (a rejection): now, or folded into the burst's next status."""
        now = time.monotonic()
        if not self.held and now - self._t_last >= self.interval:
            self._t_last = now
            self._log(text)
            self._publish()
            return
        if not self.held:
            self._timer.reset()
        self.held, self._last = self.held + 1, text

    def _flush(self) -> None:
        self._timer.cancel()
        if not self.held:
            return
        n, self.held, self._t_last = self.held, 0, time.monotonic()
        self._log(f'{n} more input(s) rejected in a burst; the last: {self._last}')
        self._publish()


def closest(name: str, known: Iterable[str]) -> Optional[str]:
    """Return the known name closest to ``name`` (``difflib``), or ``None`` if none is close."""
    hits = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    return hits[0] if hits else None


def unknown_parameters(given: Iterable[str], declared: Iterable[str]) -> list[str]:
    """
    Return one message per given parameter name that is not declared, with a suggestion.

    ``qos_overrides.*`` keys belong to rclpy's QoS overriding and are left alone.
    """
    known = sorted(set(declared))
    out = []
    for name in sorted(set(given)):
        if name in known or name.startswith('qos_overrides.'):
            continue
        hint = closest(name, known)
        out.append(f"unknown parameter '{name}'"
                   + (f" (did you mean '{hint}'?)" if hint else ''))
    return out
