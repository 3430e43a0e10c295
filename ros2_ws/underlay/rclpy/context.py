"""rclpy.context.Context: one ROS 2 session (a DDS participant, its graph, its arguments)."""
import sys
import threading
import weakref

from rclpy import _arguments


class Context:
    """Created empty; `init()` (usually through `rclpy.init`) makes it ok()."""

    def __init__(self):
        self._lock = threading.RLock()
        self._ok = False
        self._shutdown_done = False
        self._callbacks = []
        self._arguments = _arguments.RosArguments()
        self._domain_id = None
        self._participant = None
        self._graph = None
        self._executors = weakref.WeakSet()
        self._generation = 0    # bumped whenever an entity is created or destroyed
        self._csid_counter = 0

    def init(self, args=None, *, initialize_logging=True, domain_id=None):
        from rlp_underlay import dds
        from rlp_underlay.graph import Graph
        with self._lock:
            if self._ok:
                raise RuntimeError('Context.init() must only be called once')
            tokens, _ = _arguments.split_ros_args(list(sys.argv if args is None else args))
            self._arguments = _parse_or_exit(tokens)
            _apply_log_levels(self._arguments.log_levels)
            self._domain_id = dds.domain_id_from_env() if domain_id is None else domain_id
            self._participant = dds.create_participant(self._domain_id)
            self._graph = Graph(self._participant)
            self._ok = True
            self._shutdown_done = False

    # -- state --------------------------------------------------------------------------------

    def ok(self):
        return self._ok

    def get_domain_id(self):
        return self._domain_id

    @property
    def arguments(self):
        return self._arguments

    def _check(self):
        if not self._ok:
            from rclpy.exceptions import NotInitializedException
            raise NotInitializedException()

    def _next_csid(self):
        with self._lock:
            self._csid_counter += 1
            return self._graph.participant_gid[:12] + self._csid_counter.to_bytes(4, 'big')

    def _entities_changed(self):
        self._generation += 1
        self._wake_executors()

    def _wake_executors(self):
        for executor in list(self._executors):
            executor._wake()

    # -- shutdown -----------------------------------------------------------------------------

    def on_shutdown(self, callback):
        if not callable(callback):
            raise TypeError('callback should be a callable, got {}'.format(type(callback)))
        with self._lock:
            if not self._ok and self._shutdown_done:
                callback()
            else:
                self._callbacks.append(weakref.WeakMethod(callback)
                                       if hasattr(callback, '__self__') else callback)

    def shutdown(self):
        with self._lock:
            if not self._ok:
                from rclpy._rclpy_pybind11 import RCLError
                raise RCLError('failed to shutdown: rcl_shutdown already called on the given '
                               'context')
            self._do_shutdown()

    def try_shutdown(self):
        with self._lock:
            if self._ok:
                self._do_shutdown()

    def _do_shutdown(self):
        from rlp_underlay import dds
        self._ok = False
        callbacks, self._callbacks = self._callbacks, []
        for callback in callbacks:
            if isinstance(callback, weakref.WeakMethod):
                callback = callback()
                if callback is None:
                    continue
            callback()
        self._wake_executors()
        if self._graph is not None:
            self._graph.close()
        dds.delete_entity(self._participant)
        self._shutdown_done = True

    def destroy(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc_value, traceback):
        self.try_shutdown()


def _parse_or_exit(tokens):
    """Malformed --ros-args end the process with one line and exit code 2 (no traceback)."""
    try:
        return _arguments.parse_ros_args(tokens)
    except _arguments.RosArgumentError as e:
        print(f'[ERROR] [rcl]: {e}', file=sys.stderr)
        raise SystemExit(2) from None


def _apply_log_levels(levels):
    from rclpy import logging
    for logger, level in levels:
        severity = logging.get_logging_severity_from_string(level)
        if logger is None:
            logging._set_default_level(severity)
        else:
            logging.set_logger_level(logger, severity)
