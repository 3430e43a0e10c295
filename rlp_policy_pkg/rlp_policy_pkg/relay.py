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
    rclpy.init(args=args)
    node = None
    try:
        node = Relay()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
