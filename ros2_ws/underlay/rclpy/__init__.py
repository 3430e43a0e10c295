"""rclpy, the ROS 2 Python client library: this is the underlay's implementation over
Eclipse Cyclone DDS, with Jazzy's API and rmw_cyclonedds_cpp's wire behaviour."""
import signal
import threading
import weakref

from rclpy.context import Context
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import get_default_context, get_rmw_implementation_identifier  # noqa: F401
from rclpy.utilities import ok, remove_ros_args, shutdown, try_shutdown  # noqa: F401

__all__ = ['init', 'shutdown', 'try_shutdown', 'ok', 'create_node', 'spin', 'spin_once',
           'spin_until_future_complete', 'get_global_executor', 'get_default_context',
           'remove_ros_args', 'Context', 'SignalHandlerOptions']

_global_executor = None
_contexts = weakref.WeakSet()
_installed = {}


class InitContextManager:
    """What init() returns: `with rclpy.init():` shuts the context down on exit."""

    def __init__(self, context):
        self.context = context

    def __enter__(self):
        return self.context

    def __exit__(self, *exc):
        self.context.try_shutdown()


def init(*, args=None, context=None, domain_id=None,
         signal_handler_options=SignalHandlerOptions.ALL):
    context = get_default_context() if context is None else context
    context.init(args, domain_id=domain_id)
    _contexts.add(context)
    _install_signal_handlers(signal_handler_options)
    return InitContextManager(context)


def _install_signal_handlers(options):
    """On SIGINT/SIGTERM: shut every context down, then chain to the previous handler."""
    if threading.current_thread() is not threading.main_thread():
        return
    wanted = []
    if options in (SignalHandlerOptions.SIGINT, SignalHandlerOptions.ALL):
        wanted.append(signal.SIGINT)
    if options in (SignalHandlerOptions.SIGTERM, SignalHandlerOptions.ALL):
        wanted.append(signal.SIGTERM)
    for signum in wanted:
        if signum in _installed:
            continue
        previous = signal.getsignal(signum)

        def handler(received, frame, previous=previous):
            for context in list(_contexts):
                context.try_shutdown()
            if callable(previous):
                previous(received, frame)
        _installed[signum] = previous
        signal.signal(signum, handler)


def get_global_executor():
    global _global_executor
    if _global_executor is None or not _global_executor.context.ok():
        from rclpy.executors import SingleThreadedExecutor
        _global_executor = SingleThreadedExecutor()
    return _global_executor


def create_node(node_name, *, context=None, cli_args=None, namespace=None,
                use_global_arguments=True, enable_rosout=True, start_parameter_services=True,
                parameter_overrides=None, allow_undeclared_parameters=False,
                automatically_declare_parameters_from_overrides=False,
                enable_logger_service=False):
    from rclpy.node import Node
    return Node(node_name, context=context, cli_args=cli_args, namespace=namespace,
                use_global_arguments=use_global_arguments, enable_rosout=enable_rosout,
                start_parameter_services=start_parameter_services,
                parameter_overrides=parameter_overrides,
                allow_undeclared_parameters=allow_undeclared_parameters,
                automatically_declare_parameters_from_overrides=(
                    automatically_declare_parameters_from_overrides),
                enable_logger_service=enable_logger_service)


def _executor_for(node, executor):
    if executor is not None:
        return executor
    from rclpy.executors import SingleThreadedExecutor
    context = node.context
    global_executor = get_global_executor()
    if global_executor.context is context:
        return global_executor
    return SingleThreadedExecutor(context=context)


def spin_once(node, *, executor=None, timeout_sec=None):
    executor = _executor_for(node, executor)
    try:
        executor.add_node(node)
        executor.spin_once(timeout_sec=timeout_sec)
    finally:
        executor.remove_node(node)


def spin(node, executor=None):
    executor = _executor_for(node, executor)
    try:
        executor.add_node(node)
        while executor.context.ok():
            executor.spin_once()
    finally:
        executor.remove_node(node)


def spin_until_future_complete(node, future, executor=None, timeout_sec=None):
    executor = _executor_for(node, executor)
    try:
        executor.add_node(node)
        executor.spin_until_future_complete(future, timeout_sec)
    finally:
        executor.remove_node(node)
