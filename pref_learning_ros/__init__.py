"""
pref_learning_ros: active preference learning by maximum regret (Wilde, Kulić, Smith 2020).

The core (this package's top-level modules) needs only numpy and scipy; the ROS 2 nodes live
in ``pref_learning_ros.nodes`` and talk to the core through ``msg_adapters``.
"""

__version__ = '0.1.0'
