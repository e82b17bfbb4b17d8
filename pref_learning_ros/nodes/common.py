"""QoS profiles, parameter helpers, the guarded node base and the shared ``main`` of every node."""

from __future__ import annotations

import os
import signal
import sys
from typing import Any, Callable, Optional, Sequence

from pref_learning_ros.environments import load_scenario
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .guard import (check_params_files, exit_code_of, EXIT_CODES, guarded, init_failure,
                    one_line, report_fault, StartupError, unknown_parameters)
from .transport import is_loopback_profile, loopback_transport
from .trust import check_patterns, TopicTrust, trusted

__all__ = ['EXIT_CODES', 'GuardedNode', 'LATCHED', 'StartupError', 'VOLATILE', 'choice_param',
           'declare_scenario_streams', 'describe', 'guarded', 'report_fault', 'run_node',
           'trusted']

# When a node is started without ./run: a domain of its own and localhost-only discovery.
DEFAULT_DOMAIN_ID = 42

# State topics (the current query, summary, status, estimate, plan, map): late joiners get
# the last sample, as Nav2 does for /map.
LATCHED = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Operator input and request/reply traffic: matches `ros2 topic pub` and never replays old
# answers to a restarted learner.
VOLATILE = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def describe(text: str, *, lo: Optional[float] = None, hi: Optional[float] = None,
             integer: bool = False, read_only: bool = False,
             choices: Optional[Sequence[str]] = None) -> ParameterDescriptor:
    """Build a ``ParameterDescriptor`` with a description and, if given, a range."""
    if choices:
        text = f"{text} (one of: {', '.join(choices)})"
    d = ParameterDescriptor(description=text, read_only=read_only)
    if lo is not None and hi is not None:
        if integer:
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                         to_value=float(hi), step=0.0)]
    return d


def choice_param(node: Node, name: str, default: str, choices: Sequence[str],
                 text: str) -> str:
    """Declare a string parameter that must be one of ``choices``; raise if it is not."""
    value = node.declare_parameter(name, default, describe(text, choices=choices,
                                                           read_only=True)).value
    if value not in choices:
        raise ValueError(f"parameter {name} must be one of {', '.join(choices)}, got {value!r}")
    return value


def declare_scenario_streams(node: Node, scenario_help: str, run_help: str
                             ) -> tuple[Any, int, int]:
    """Declare ``scenario``, ``seed`` and ``run``; return the loaded scenario, seed and run."""
    dp = node.declare_parameter
    name = dp('scenario', 'mobile-s', describe(scenario_help, read_only=True)).value
    seed = dp('seed', 0, describe('base seed of the random streams', lo=0, hi=2**31 - 1,
                                  integer=True, read_only=True)).value
    run = dp('run', 0, describe(run_help, lo=0, hi=2**31 - 1, integer=True,
                                read_only=True)).value
    return load_scenario(name), seed, run


class GuardedNode(Node):
    """
    A node whose parameters and callbacks fail clearly.

    * an int given for a double parameter (``p:=1``) is taken as that double;
    * parameters declared with a type only get an empty value, so ``ros2 param dump`` and
      ``ros2 param get`` show them (rclpy refuses to return an unset parameter);
    * every ``trusted`` callback's trust-list parameter is declared here;
    * ``check_parameters`` refuses a parameter (or params-file key) nobody declared.
    """

    def __init__(self, node_name: str, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.faults = 0
        self._trust: dict[tuple[str, str], TopicTrust] = {}
        params = sorted({getattr(getattr(type(self), a, None), 'trust_param', '')
                         for a in dir(type(self))} - {''})
        for name in params:
            check_patterns(f'parameter {name}', self.declare_parameter(
                name, Parameter.Type.STRING_ARRAY, describe(
                    'fnmatch patterns of the fully qualified node names trusted to publish on '
                    "this input, e.g. ['/learner']; empty: anyone", read_only=True)).value)

    def declare_parameter(self, name: str, value: Any = None,
                          descriptor: Optional[ParameterDescriptor] = None,
                          ignore_override: bool = False) -> Parameter:
        """Declare like rclpy, with the int-for-double and typed-empty rules above."""
        given = getattr(self, '_parameter_overrides', {}).get(name)
        if (isinstance(value, float) and given is not None and not ignore_override
                and given.type_ == Parameter.Type.INTEGER):
            self._parameter_overrides[name] = Parameter(name, Parameter.Type.DOUBLE,
                                                        float(given.value))
        param = super().declare_parameter(name, value, descriptor, ignore_override)
        if (isinstance(value, Parameter.Type) and param.value is None
                and value in _EMPTY_ARRAYS):
            # rclpy returns nothing for an unset parameter; give it its empty value
            self._parameters[name] = Parameter(name, value, [])
            param = self._parameters[name]
        return param

    def topic_trust(self, topic: str, param: str) -> TopicTrust:
        """Return the trust state of ``topic`` (resolved with remapping) under ``param``."""
        key = (topic, param)
        if key not in self._trust:
            patterns = self.get_parameter(param).value or []
            self._trust[key] = TopicTrust(self.resolve_topic_name(topic), patterns)
        return self._trust[key]

    def check_parameters(self) -> None:
        """Raise ``StartupError`` naming every given parameter that no one declared."""
        given = getattr(self, '_parameter_overrides', {})
        problems = unknown_parameters(given, self._parameters)
        if problems:
            known = ', '.join(sorted(self._parameters))
            raise StartupError(f"{'; '.join(problems)}; known: {known}", 'unknown_parameter')


_EMPTY_ARRAYS = (Parameter.Type.STRING_ARRAY, Parameter.Type.DOUBLE_ARRAY,
                 Parameter.Type.INTEGER_ARRAY, Parameter.Type.BOOL_ARRAY)


def private_discovery(env: Optional[dict] = None, warn: Callable[[str], None] = print
                      ) -> list[str]:
    """
    Set localhost discovery and domain ``DEFAULT_DOMAIN_ID``; warn on risky settings.

    Only unset variables are set (``./run`` and the tests set their own). Returns the
    warnings, each also passed to ``warn``.
    """
    env = os.environ if env is None else env
    notes = []
    if not env.get('ROS_DOMAIN_ID'):
        env['ROS_DOMAIN_ID'] = str(DEFAULT_DOMAIN_ID)
        notes.append(f'ROS_DOMAIN_ID is unset: using {DEFAULT_DOMAIN_ID} (export '
                     f'ROS_DOMAIN_ID={DEFAULT_DOMAIN_ID} in the shells that talk to this node)')
    elif env['ROS_DOMAIN_ID'].strip() == '0':
        notes.append('ROS_DOMAIN_ID is 0, the domain every ROS machine shares by default: '
                     'anyone on it can answer for the operator')
    if not env.get('ROS_AUTOMATIC_DISCOVERY_RANGE'):
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    elif env['ROS_AUTOMATIC_DISCOVERY_RANGE'].strip().upper() not in ('LOCALHOST', 'OFF') \
            and not is_loopback_profile(env):   # set by loopback_transport: localhost only
        notes.append(f"ROS_AUTOMATIC_DISCOVERY_RANGE is {env['ROS_AUTOMATIC_DISCOVERY_RANGE']}:"
                     ' nodes on other machines of the subnet can reach this one')
    for note in notes:
        warn(f'warning: {note}')
    return notes


def _prog(factory: Callable[..., Any]) -> str:
    """Return the program name of a node class: ``LearnerNode`` -> ``learner_node``."""
    name = getattr(factory, '__name__', 'node')
    return ''.join(f'_{c.lower()}' if c.isupper() else c for c in name).lstrip('_')


def run_node(factory: Callable[..., Node], args: Optional[list[str]] = None,
             **kwargs: Any) -> None:
    """
    Run a node the ros2/demos way: init, spin, clean up on Ctrl-C or shutdown.

    A node that cannot start prints one line ``<node>: error: ...`` (no traceback) and exits
    with the code ``EXIT_CODES`` gives its kind of failure.
    """
    prog = _prog(factory)

    def say(text: str) -> None:
        print(f'{prog}: {text}', file=sys.stderr)

    private_discovery(warn=say)
    loopback_transport(warn=say)    # a restart after a crash must be heard (transport.py)
    try:
        check_params_files(sys.argv if args is None else args)
        rclpy.init(args=args)
    except StartupError as exc:
        say(f'error: {exc}')
        sys.exit(EXIT_CODES[exc.kind])
    except Exception as exc:  # noqa: B902 - rcl refused the command line: one line, exit 3
        say(f'error: {init_failure(exc)}')
        sys.exit(EXIT_CODES['parameter'])
    node = None
    code = 0
    try:
        node = factory(**kwargs)
        if isinstance(node, GuardedNode):
            node.check_parameters()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: B902 - any start-up failure is one line and an exit code
        code = exit_code_of(exc)
        print(f'{prog}: error: {one_line(exc)}', file=sys.stderr, flush=True)
    if code == 0 and node is not None:
        code = _spin(node, prog)
    # A second Ctrl-C (a terminal's and a launcher's SIGINT) must not break the clean-up.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if node is not None:
        node.destroy_node()
    rclpy.try_shutdown()
    if code:
        sys.exit(code)


def _spin(node: Node, prog: str) -> int:
    """
    Spin ``node`` until shutdown; return 0, or ``EXIT_CODES['runtime']`` for an escaped error.

    rclpy's SIGINT handler shuts the context down from another thread: when that lands between
    two waits, the executor's next wait set fails with ``RCLError`` ("the given context is not
    valid") instead of ``ExternalShutdownException`` (ros2/rclpy#398, ros2/ros2cli#854). An
    error raised once the context is shut down is that race, a clean stop; the same error on a
    live context is a bug and says so.
    """
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: B902 - callbacks are guarded; this is a bug, say it
        if not node.context.ok():
            return 0
        print(f'{prog}: error: {one_line(exc)}', file=sys.stderr, flush=True)
        return EXIT_CODES['runtime']
    return 0
