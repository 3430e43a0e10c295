"""A minimal heartbeat: publishes std_msgs/UInt32 on /heartbeat at 1 Hz (placeholder until driver_node)."""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import UInt32


class Heartbeat(Node):

    def __init__(self):
        super().__init__('heartbeat')
        self._beats = 0
        self._pub = self.create_publisher(UInt32, 'heartbeat', 10)
        self._timer = self.create_timer(1.0, self._on_timer)

    def _on_timer(self):
        self._beats += 1
        self._pub.publish(UInt32(data=self._beats))


def main(args=None):
    try:
        with rclpy.init(args=args):
            rclpy.spin(Heartbeat())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


if __name__ == '__main__':
    main()
