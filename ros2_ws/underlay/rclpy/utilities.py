"""rclpy.utilities: the default context and the helpers around it."""
import threading

from rclpy import _arguments

_default_context = None
_default_lock = threading.Lock()


def get_default_context(*, shutting_down=False):
    global _default_context
    with _default_lock:
        if _default_context is None:
            from rclpy.context import Context
            _default_context = Context()
        return _default_context


def ok(*, context=None):
    return (context or get_default_context()).ok()


def shutdown(*, context=None, uninstall_handlers=None):
    (context or get_default_context()).shutdown()


def try_shutdown(*, context=None, uninstall_handlers=None):
    (context or get_default_context()).try_shutdown()


def remove_ros_args(args=None):
    import sys
    return _arguments.remove_ros_args(sys.argv if args is None else args)


def get_rmw_implementation_identifier():
    return 'rmw_cyclonedds_cpp'


def timeout_sec_to_nsec(timeout_sec):
    if timeout_sec is None or timeout_sec < 0:
        return -1
    return int(float(timeout_sec) * 1e9)
