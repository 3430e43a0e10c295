"""A talker and a listener on /chatter, as in ros2/demos: stand-ins for the nodes of a user's
package in the tests of the ros2 command and launch (installed by test_cli_support.chatter_env
as package `chatter`; the project ships no such nodes)."""
import sys

from rclpy.node import Node
from std_msgs.msg import String

from rlp_description.node_main import run


class Talker(Node):

    def __init__(self):
        super().__init__('talker')
        self.declare_parameter('rate', 2.0)
        self.count = 0
        self.pub = self.create_publisher(String, 'chatter', 10)
        self.create_timer(1.0 / self.get_parameter('rate').value, self.on_timer)

    def on_timer(self):
        msg = String(data=f'Hello World: {self.count}')
        self.count += 1
        self.get_logger().info(f'Publishing: "{msg.data}"')
        self.pub.publish(msg)


class Listener(Node):

    def __init__(self):
        super().__init__('listener')
        self.create_subscription(String, 'chatter', self.on_message, 10)

    def on_message(self, msg):
        self.get_logger().info(f'I heard: "{msg.data}"')


if __name__ == '__main__':
    sys.exit(run({'talker': Talker, 'listener': Listener}[sys.argv[1]]))
