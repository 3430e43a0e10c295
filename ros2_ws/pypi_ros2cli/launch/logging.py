"""Launch's own log lines, formatted as ROS 2 prints them: `[INFO] [launch]: message`.

Everything goes to stdout (one lock, so lines from the output-pumping threads never interleave)
and to `launch.log` in this run's log directory. `ros2 launch` prints that directory first.
"""
import datetime
import os
import socket
import sys
import threading

_lock = threading.Lock()
_log_file = None
_log_dir = None
_debug = bool(os.environ.get('LAUNCH_DEBUG'))

LEVELS = ('DEBUG', 'INFO', 'WARNING', 'ERROR', 'FATAL')


def _default_log_root():
    # Same precedence as rcl_logging: ROS_LOG_DIR, then $ROS_HOME/log, then ~/.ros/log.
    if os.environ.get('ROS_LOG_DIR'):
        return os.path.expanduser(os.environ['ROS_LOG_DIR'])
    ros_home = os.environ.get('ROS_HOME') or os.path.join(os.path.expanduser('~'), '.ros')
    return os.path.join(ros_home, 'log')


def get_log_dir():
    """Create (once) and return this launch's log directory, named as ROS 2 names it."""
    global _log_dir, _log_file
    with _lock:
        if _log_dir is None:
            stamp = datetime.datetime.now().strftime('%Y-%m-%d-%H-%M-%S-%f')
            _log_dir = os.path.join(
                _default_log_root(), f'{stamp}-{socket.gethostname()}-{os.getpid()}')
            try:
                os.makedirs(_log_dir, exist_ok=True)
                _log_file = open(os.path.join(_log_dir, 'launch.log'), 'a', encoding='utf-8')
            except OSError:
                _log_file = None  # a read-only home must not stop a launch
        return _log_dir


def write(line, *, screen=True, log=True, stream=None):
    """Write one line to the screen and/or launch.log."""
    with _lock:
        if screen:
            out = stream or sys.stdout
            try:
                out.write(line + '\n')
                out.flush()
            except (BrokenPipeError, ValueError):
                pass  # the reader of our stdout went away; keep shutting down cleanly
        if log and _log_file is not None:
            now = datetime.datetime.now().timestamp()
            _log_file.write(f'{now:.7f} {line}\n')
            _log_file.flush()


class Logger:
    """A named logger with the methods launch files and actions use."""

    def __init__(self, name):
        self.name = name

    def _log(self, level, msg):
        write(f'[{level}] [{self.name}]: {msg}')

    def debug(self, msg):
        if _debug:
            self._log('DEBUG', msg)

    def info(self, msg):
        self._log('INFO', msg)

    def warning(self, msg):
        self._log('WARNING', msg)

    warn = warning

    def error(self, msg):
        self._log('ERROR', msg)

    def fatal(self, msg):
        self._log('FATAL', msg)


def set_debug(enabled):
    """`ros2 launch -d`: also print DEBUG lines (tracebacks of launch file errors)."""
    global _debug
    _debug = bool(enabled)


def get_logger(name='launch'):
    return Logger(name)
