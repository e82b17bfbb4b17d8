"""The demo's process runner: environments, command lines, and stopping with SIGINT."""

import doctest
import sys

from pref_learning_ros.nodes import process_runner
from pref_learning_ros.nodes.process_runner import node_command, node_env, NodeProcesses

# A stand-in node: exits 0 on SIGINT (as the real nodes do), or hangs if told to ignore it.
# Like rclpy.init, it installs its SIGINT handler itself: started from a background job of a
# non-interactive shell (a CI runner's `cmd &`), a process inherits SIGINT ignored, and Python
# then keeps it ignored instead of raising KeyboardInterrupt.
FAKE_NODE = """
import signal, sys, time
signal.signal(signal.SIGINT,
              signal.SIG_IGN if sys.argv[1] == 'ignore' else signal.default_int_handler)
print('up', flush=True)
try:
    time.sleep(60)
except KeyboardInterrupt:
    sys.exit(0)
"""


def test_doctests_run():
    result = doctest.testmod(process_runner, verbose=False)
    assert result.attempted >= 3 and result.failed == 0


def test_env_puts_this_source_tree_first_and_keeps_the_rest():
    env = node_env(7, base={'PYTHONPATH': '/elsewhere', 'HOME': '/h'})
    assert env['PYTHONPATH'].split(':') == [process_runner.SOURCE_ROOT, '/elsewhere']
    assert env['HOME'] == '/h' and env['ROS_DOMAIN_ID'] == '7'


def test_command_runs_the_module_without_an_exec_dir():
    cmd = node_command('planner_node', {'scenario': 'driver', 'start_goal_pair': 1}, 'info')
    assert cmd[:3] == [sys.executable, '-m', 'pref_learning_ros.nodes.planner_node']
    assert cmd[3:] == ['--ros-args', '--log-level', 'info', '-p', 'scenario:=driver',
                       '-p', 'start_goal_pair:=1']


class FakeProcesses(NodeProcesses):
    """Start the stand-in script instead of a node, with the mode as its argument."""

    def start(self, node, params):
        import subprocess
        self.procs.append(subprocess.Popen([sys.executable, '-c', FAKE_NODE, params['mode']],
                                           stdout=subprocess.PIPE, text=True))
        self.names.append(node)
        assert self.procs[-1].stdout.readline() == 'up\n'      # its SIGINT handler is set


def test_stop_sends_sigint_and_kills_only_what_hangs():
    nodes = FakeProcesses({})
    nodes.start('good', {'mode': 'clean'})
    nodes.start('stuck', {'mode': 'ignore'})
    assert nodes.any_running() and not nodes.any_exited()
    codes = nodes.stop(timeout=1.0)
    assert codes == [0, None]                   # clean exit; killed after the timeout
    assert not nodes.any_running()
