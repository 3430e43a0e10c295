"""A minimal relay: republishes /chatter on /chatter_relay (placeholder until policy_node)."""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import String


class Relay(Node):

    def __init__(self):
        super().__init__('relay')
        self._pub = self.create_publisher(String, 'chatter_relay', 10)
        self._sub = self.create_subscription(String, 'chatter', self._pub.publish, 10)


def main(args=None):
    try:
        with rclpy.init(args=args):
            rclpy.spin(Relay())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


if __name__ == '__main__':
    main()
