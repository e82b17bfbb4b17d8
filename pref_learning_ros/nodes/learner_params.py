"""The learner node's parameters (declared with ranges and descriptions) and its QoS."""

from __future__ import annotations

from typing import Any

from pref_learning_ros.core.bank import REGRET_FORMS
from pref_learning_ros.core.methods import ALL_METHODS, DEFAULT_METHOD
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile

from .common import choice_param, describe, VOLATILE

# Answers come in bursts (an operator tool, a retrying script, junk from another node). KEEP_LAST
# (depth 1000) dropped the oldest unread answers of a flood silently (the middleware reports no
# loss for that): KEEP_ALL keeps every answer until it is read, and a reliable writer whose
# samples do not fit (Fast DDS: 5000 unread) resends them instead of losing them.
ANSWERS = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_ALL,
                     reliability=VOLATILE.reliability, durability=VOLATILE.durability)
REPLIES = QoSProfile(depth=100, history=VOLATILE.history, reliability=VOLATILE.reliability,
                     durability=VOLATILE.durability)


def declare_learner_parameters(node: Node) -> dict[str, Any]:
    """Declare the learner's parameters (besides scenario, seed, run); return their values."""
    scen = node.scenario
    specs = [
        ('bank_size', scen.bank_size, '|Ω|, sampled weights in the bank', (2, 100000, True)),
        ('p', scen.p, 'probability that an answer is right (p-model); must be > 0.5',
         (0.5, 1.0, False)),
        ('max_iterations', 10, 'number of answers to collect', (1, 100000, True)),
        ('stop_threshold', 0.0, 'stop early at this path error tau (lookahead: once the chance '
         'of an error above tau is below 1 in 10; others: open regret below tau; 0: never)',
         (0.0, 1e9, False)),
        ('request_block', 50, 'weights per planner request while building Ω',
         (1, 100000, True)),
        ('request_window', 8, 'planner requests in flight at once (paced below its queue)',
         (1, 1000, True)),
        ('request_timeout', 2.0, 'seconds before an unanswered planner request is sent again',
         (0.05, 600.0, False)),
        ('planner_timeout', 5.0, 'seconds without planner progress before status says '
         '"waiting: no planner" (0: never)', (0.0, 86400.0, False)),
        ('answer_timeout', 120.0, 'seconds without an answer before status says "waiting: '
         'no answer for ... s" (0: never)', (0.0, 86400.0, False)),
        ('heartbeat_period', 1.0, 'seconds between status heartbeats', (0.05, 3600.0, False)),
        ('planner_name', '', 'accept replies only from this planner node (fully qualified), '
         '"" for any', None),
        ('frame_id', 'map', 'frame of the query paths', None),
        ('session', 'auto', 'journal answers under this session name and resume it on '
         'restart ("auto": a name derived from scenario, seed, run, method and a digest of the '
         'rest; "": no journal, with a warning)', None),
        ('journal_repair', False, 'a damaged journal: go on with the records that can be read '
         '(the damaged file kept aside) instead of refusing to start', None),
        ('journal_folder', '', 'folder of the session journals ("": $PREF_LEARNING_STATE or '
         '~/.local/state/pref_learning_ros)', None),
    ]
    out = {}
    for name, default, text, rng in specs:
        lim = {} if rng is None else {'lo': rng[0], 'hi': rng[1], 'integer': rng[2]}
        out[name] = node.declare_parameter(name, default, describe(
            text, read_only=True, **lim)).value
    out['method'] = choice_param(node, 'method', DEFAULT_METHOD, ALL_METHODS, 'learner')
    out['form'] = choice_param(node, 'form', 'excess', REGRET_FORMS, 'regret form')
    hist = node.declare_parameter('history', Parameter.Type.STRING_ARRAY, describe(
        "answers to replay once Ω is built, e.g. ['1:A', '2:B']", read_only=True)).value
    out['history'] = list(hist or [])
    if not 0.5 < out['p'] <= 1.0:
        raise ValueError(f"parameter p must be in (0.5, 1], got {out['p']}")
    return out
