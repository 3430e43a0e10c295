"""A minimal talker: publishes std_msgs/String on /chatter at 2 Hz (placeholder until sim_node)."""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import String


class Talker(Node):

    def __init__(self):
        super().__init__('talker')
        self.declare_parameter('rate', 2.0)
        self._count = 0
        self._pub = self.create_publisher(String, 'chatter', 10)
        period = 1.0 / self.get_parameter('rate').value
        self._timer = self.create_timer(period, self._on_timer)

    def _on_timer(self):
        msg = String(data=f'Hello World: {self._count}')
        self._count += 1
        self.get_logger().info(f'Publishing: "{msg.data}"')
        self._pub.publish(msg)


def main(args=None):
    rclpy.init(args=args)
    node = None
    try:
        node = Talker()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
