"""
The DDS transport of a node process: loopback UDP rather than shared memory, so a restart is heard.

Fast DDS 2.14 (Jazzy) loses a restarted process's shared-memory traffic: a participant that
reuses the shared-memory port of a process killed by SIGKILL finds the port a zombie and
re-creates it, while a long-lived writer keeps pushing into the removed segment. The restarted
node discovers every peer and is never sent a sample (eProsima/Fast-DDS#5469 and #5053; the
fix proposed in #4728 and #4737 is not released). A learner restarted after a crash would wait
for planner replies forever. ``scripts/restart_check.py`` shows it: over three runs of 60
restarts of a subscriber to a steady publisher, 5 of 180 heard nothing in 15 s with rmw's
LOCALHOST transports, 0 of 120 with the profile below (``docs/reliability.md``).

Under ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` rmw_fastrtps always adds a shared-memory
transport, whatever an XML profile says. So each node of this package, before ``rclpy.init``,
swaps LOCALHOST for ``SYSTEM_DEFAULT`` plus the bundled ``fastdds_loopback_udp.xml``: LOCALHOST
without shared memory (UDPv4 bound to 127.0.0.1, unicast discovery of participant ids 0..31, no
multicast). Peers started with LOCALHOST (``ros2`` CLI, Nav2, RViz) discover these nodes as
before and talk to them over loopback UDP.
"""

from __future__ import annotations

import os
from typing import Callable, MutableMapping, Optional

__all__ = ['OPT_OUT', 'PROFILE', 'is_loopback_profile', 'loopback_transport']

PROFILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'fastdds_loopback_udp.xml')
OPT_OUT = 'PREF_LEARNING_ROS_SHM'            # =1: keep rmw's LOCALHOST transports (with SHM)
_PROFILE_VARS = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
_CWD_PROFILES = ('DEFAULT_FASTRTPS_PROFILES.xml', 'DEFAULT_FASTDDS_PROFILES.xml')


def loopback_transport(env: Optional[MutableMapping[str, str]] = None,
                       cwd: Optional[str] = None,
                       warn: Callable[[str], None] = lambda text: None) -> Optional[str]:
    """
    Give a Fast DDS LOCALHOST node the loopback UDP profile; return why not, or ``None``.

    Only a plain localhost Fast DDS setup is changed: another middleware, another discovery
    range, static peers, the deprecated ``ROS_LOCALHOST_ONLY``, a profile file of the user's
    (by variable or in the working directory) or ``PREF_LEARNING_ROS_SHM=1`` leave ``env`` as
    it is. A missing bundled profile (a broken install) is also passed to ``warn``.

    >>> env = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    >>> loopback_transport(env), env['ROS_AUTOMATIC_DISCOVERY_RANGE']
    (None, 'SYSTEM_DEFAULT')
    >>> loopback_transport({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'})
    'discovery range SUBNET'
    """
    env = os.environ if env is None else env
    rmw = env.get('RMW_IMPLEMENTATION', '').strip()
    if env.get(OPT_OUT, '').strip() not in ('', '0'):
        return f'{OPT_OUT} is set'
    if rmw and not rmw.startswith('rmw_fastrtps'):
        return f'middleware {rmw}'
    scope = env.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '').strip().upper()
    if scope != 'LOCALHOST':
        return f'discovery range {scope or "unset"}'
    if env.get('ROS_STATIC_PEERS', '').strip() or env.get('ROS_LOCALHOST_ONLY', '').strip():
        return 'ROS_STATIC_PEERS or ROS_LOCALHOST_ONLY is set'
    own = [v for v in _PROFILE_VARS if env.get(v)]
    own += [f for f in _CWD_PROFILES if os.path.isfile(os.path.join(cwd or os.getcwd(), f))]
    if own:
        return f'a Fast DDS profile of your own ({own[0]})'
    if not os.path.isfile(PROFILE):
        warn(f'warning: {PROFILE} is missing: using shared memory, which a restart after a '
             'crash may not hear')
        return f'{PROFILE} is missing'
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'
    for var in _PROFILE_VARS:
        env[var] = PROFILE
    return None


def is_loopback_profile(env: MutableMapping[str, str]) -> bool:
    """Say whether ``env`` is what ``loopback_transport`` set (a child of a node inherits it)."""
    return (env.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '').strip().upper() == 'SYSTEM_DEFAULT'
            and env.get('FASTRTPS_DEFAULT_PROFILES_FILE') == PROFILE)
