"""
Flood ``query/answer`` from another process: junk answers around real ones (``test_floods``).

``python flood_answers.py <junk> <first id> <real answers>``: a ``junk`` node publishes
``<junk>`` junk answers, a ``real`` node one of ``<first id> B``, ``<first id + 1> B``, ...
after each equal share of them; both stay up until the learner has read everything.
"""

import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String


def main() -> None:
    junk_n, first, real_n = (int(a) for a in sys.argv[1:4])
    rclpy.init()
    junk_node, real_node = rclpy.create_node('junk'), rclpy.create_node('real')
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    junk = junk_node.create_publisher(String, 'query/answer', qos)
    real = real_node.create_publisher(String, 'query/answer', qos)
    ex = SingleThreadedExecutor()
    for n in (junk_node, real_node):
        ex.add_node(n)
    end = time.monotonic() + 30
    while time.monotonic() < end and min(junk.get_subscription_count(),
                                         real.get_subscription_count()) == 0:
        ex.spin_once(timeout_sec=0.05)
    time.sleep(0.5)                                 # the learner has matched us both
    for k in range(real_n):
        for n in range(junk_n // real_n):
            junk.publish(String(data=f'junk {n}'))
        real.publish(String(data=f'{first + k} B'))
    print('published', flush=True)
    end = time.monotonic() + 30
    while time.monotonic() < end and not sys.stdin.readline():
        pass                                        # the test closes stdin when done
    for n in (junk_node, real_node):
        n.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
