"""
Property-based fuzz of every subscription of every node (issue 11 acceptance).

Seeded (``derandomize=True``) and bounded: at least ``PER_TOPIC`` generated messages per
subscription, F1-F8 among them, called in-process, plus a share over DDS. No node may die,
no belief may change, and the session then completes equal to the core run.
``scripts/stress.py`` runs the same campaign with 10,000 per subscription.
"""

import json

from fuzz_session import campaign, console_campaign, nav_campaign
from test_map_nodes import scenario_file

PER_TOPIC = 2000
DDS_PER_TOPIC = 200
# poses, maps and the console's topics: the measured failures came at 59 in 750 poses and
# after ~2,200 status messages, so a few hundred per topic finds each class many times
NAV_PER_TOPIC = 150
CONSOLE_PER_TOPIC = 200


def test_every_subscription_survives_hostile_input_and_the_session_matches_the_core(graph):
    out = campaign(graph, PER_TOPIC, DDS_PER_TOPIC)
    in_process = {k: v for k, v in out['counts'].items() if not k.startswith('dds ')}
    assert len(in_process) == 12 and min(in_process.values()) >= PER_TOPIC, out['counts']
    assert min(v for k, v in out['counts'].items() if k.startswith('dds ')) >= DDS_PER_TOPIC
    assert out['answers'] == out['core_answers']
    assert out['queries'] == out['core_queries']
    assert all(r > 0 for r in out['rejected'].values()), out['rejected']


def test_pose_and_map_inputs_of_a_map_learner_are_refused_with_a_reason(graph, tmp_path):
    out = nav_campaign(graph, str(scenario_file(tmp_path)), NAV_PER_TOPIC)
    assert min(out['counts'].values()) >= NAV_PER_TOPIC, out['counts']
    assert out['faults'] == 0 and out['rejected'] > 0, out      # a reason each, no crash


def test_every_console_subscription_survives_hostile_input(graph):
    out = console_campaign(graph, CONSOLE_PER_TOPIC)
    assert min(out['counts'].values()) >= CONSOLE_PER_TOPIC, out['counts']
    assert out['rejected'] > CONSOLE_PER_TOPIC
    json.dumps(out['state'], allow_nan=False)            # the page can still read its state
