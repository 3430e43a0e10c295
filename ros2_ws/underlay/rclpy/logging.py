"""rclpy.logging: named loggers with rcutils' severity levels and console format."""
import os
import sys
import threading
import time
from enum import IntEnum


class LoggingSeverity(IntEnum):
    UNSET = 0
    DEBUG = 10
    INFO = 20
    WARN = 30
    ERROR = 40
    FATAL = 50


_levels = {}
_default_level = LoggingSeverity.INFO
_lock = threading.Lock()
_FORMAT = os.environ.get('RCUTILS_CONSOLE_OUTPUT_FORMAT', '[{severity}] [{time}] [{name}]: {message}')
_NAMES = {LoggingSeverity.DEBUG: 'DEBUG', LoggingSeverity.INFO: 'INFO',
          LoggingSeverity.WARN: 'WARN', LoggingSeverity.ERROR: 'ERROR',
          LoggingSeverity.FATAL: 'FATAL'}


def get_logging_severity_from_string(log_severity):
    try:
        return LoggingSeverity[log_severity.upper().replace('WARNING', 'WARN')]
    except KeyError:
        raise ValueError(f'Unknown logging severity: {log_severity!r}') from None


def set_logger_level(name, level, detailed_error=False):
    with _lock:
        _levels[name] = LoggingSeverity(level)


def get_logger_effective_level(name):
    while name:
        if name in _levels:
            return _levels[name]
        name = name.rpartition('.')[0]
    return _default_level


def _set_default_level(level):
    global _default_level
    _default_level = LoggingSeverity(level)


class RcutilsLogger:
    """The object `node.get_logger()` returns; supports once, skip_first and throttling."""

    def __init__(self, name=''):
        self.name = name
        self._seen = {}

    def get_child(self, name):
        if not name:
            raise ValueError('Child logger name must not be empty.')
        return RcutilsLogger(f'{self.name}.{name}' if self.name else name)

    def set_level(self, level):
        set_logger_level(self.name, level)

    def get_effective_level(self):
        return get_logger_effective_level(self.name)

    def is_enabled_for(self, severity):
        return LoggingSeverity(severity) >= self.get_effective_level()

    def log(self, message, severity, *, once=False, skip_first=False,
            throttle_duration_sec=None, throttle_time_source_type=None):
        if not self.is_enabled_for(severity):
            return False
        if once or skip_first or throttle_duration_sec:
            frame = sys._getframe(2)
            key = (frame.f_code.co_filename, frame.f_lineno)
            now = time.monotonic()
            count, last = self._seen.get(key, (0, None))
            self._seen[key] = (count + 1, last)
            if once and count > 0:
                return False
            if skip_first and count == 0:
                return False
            if throttle_duration_sec and last is not None and now - last < throttle_duration_sec:
                return False
            self._seen[key] = (count + 1, now)
        line = _FORMAT.format(severity=_NAMES[LoggingSeverity(severity)],
                              time=f'{time.time():.9f}', name=self.name, message=message,
                              function_name='', file_name='', line_number='')
        stream = sys.stderr
        try:
            stream.write(line + '\n')
            stream.flush()
        except (ValueError, OSError):  # stream closed at interpreter exit
            pass
        return True

    def debug(self, message, **kwargs):
        return self.log(message, LoggingSeverity.DEBUG, **kwargs)

    def info(self, message, **kwargs):
        return self.log(message, LoggingSeverity.INFO, **kwargs)

    def warning(self, message, **kwargs):
        return self.log(message, LoggingSeverity.WARN, **kwargs)

    warn = warning

    def error(self, message, **kwargs):
        return self.log(message, LoggingSeverity.ERROR, **kwargs)

    def fatal(self, message, **kwargs):
        return self.log(message, LoggingSeverity.FATAL, **kwargs)


def get_logger(name):
    if not name:
        raise ValueError('Logger name must not be empty.')
    return RcutilsLogger(name)
