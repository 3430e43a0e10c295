"""LaunchService: visits launch descriptions, runs their processes and shuts them all down.

One loop on the calling thread does all the work; helper threads (output readers, process
waiters) only post callables to it. Shutdown follows ROS 2: SIGINT to every process, then
SIGTERM after `sigterm_timeout` seconds and SIGKILL after `sigkill_timeout` more.
"""
import heapq
import itertools
import os
import queue
import signal
import threading
import time
import traceback

from . import logging as launch_logging
from .child_process import ChildProcess
from .launch_context import LaunchContext

_POLL_S = 0.05  # how often the loop looks at signal flags while waiting


class _Timer:

    def __init__(self, when, callback, cancel_on_shutdown):
        self.when = when
        self.callback = callback
        self.cancel_on_shutdown = cancel_on_shutdown
        self.cancelled = False

    def cancel(self):
        self.cancelled = True


class _RunningProcess:
    """A process the service started, with what it needs to stop or respawn it."""

    def __init__(self, spec, label):
        self.spec = spec
        self.label = label
        self.logger = launch_logging.get_logger(label)
        self.child = None
        self.stopping = False
        self.timers = []  # escalation timers, cancelled once the process has exited


class LaunchService:

    def __init__(self, *, argv=None, noninteractive=False, debug=False):
        self.context = LaunchContext(argv=argv, noninteractive=noninteractive)
        self.context._service = self
        self.debug = debug
        if debug:
            launch_logging.set_debug(True)
        self._logger = launch_logging.get_logger('launch')
        self._to_visit = []
        self._posted = queue.Queue()
        self._timers = []
        self._timer_seq = itertools.count()
        self._running = []
        self._process_count = 0
        self._signals = []
        self._return_code = 0
        self._temp_files = []

    # --- API used by launch files, ros2 launch and actions -------------------------------

    def include_launch_description(self, launch_description):
        self._to_visit.append(launch_description)

    def shutdown(self, reason='shutdown requested'):
        """Ask the loop to stop everything; safe to call from any thread."""
        self._posted.put(lambda: self._begin_shutdown(reason))

    def call_soon(self, callback):
        self._posted.put(callback)

    def call_later(self, delay, callback, *, cancel_on_shutdown=True):
        timer = _Timer(time.monotonic() + max(0.0, delay), callback, cancel_on_shutdown)
        heapq.heappush(self._timers, (timer.when, next(self._timer_seq), timer))
        return timer

    def add_temp_file(self, path):
        """Remove this file when the launch ends (e.g. generated parameter files)."""
        self._temp_files.append(path)

    def visit(self, entity):
        """Visit an entity and, depth first, everything it returns."""
        for sub in entity.visit(self.context) or []:
            self.visit(sub)

    def start_process(self, spec):
        """Start a process described by `spec` (see actions.execute_process.ProcessSpec)."""
        if self.context.is_shutdown:
            return None
        self._process_count += 1
        proc = _RunningProcess(spec, f'{spec.name}-{self._process_count}')
        self._spawn(proc)
        return proc

    # --- the loop ------------------------------------------------------------------------

    def run(self, *, shutdown_when_idle=True):
        """Run until every process has ended (or shutdown); return the exit code."""
        log_dir = launch_logging.get_log_dir()
        self._logger.info(f'All log files can be found below {log_dir}')
        self._logger.info('Default logging verbosity is set to INFO')
        previous = self._install_signal_handlers()
        try:
            while self._to_visit:
                self._guarded(self.visit, self._to_visit.pop(0))
            while True:
                self._handle_signals()
                self._run_due_timers()
                if shutdown_when_idle and self._idle():
                    break
                try:
                    callback = self._posted.get(timeout=self._wait_time())
                except queue.Empty:
                    continue
                self._guarded(callback)
        finally:
            self._kill_leftovers()
            self._restore_signal_handlers(previous)
            for path in self._temp_files:
                try:
                    os.unlink(path)
                except OSError:
                    pass
        return self._return_code

    def _guarded(self, fn, *args):
        try:
            fn(*args)
        except Exception as e:  # a broken launch file ends the launch, not the interpreter
            self._logger.error(f'Caught exception in launch (see debug for traceback): {e}')
            self._logger.debug(traceback.format_exc())
            self._return_code = 1
            self._begin_shutdown('exception in launch')

    def _idle(self):
        pending_timers = any(not t.cancelled for _, _, t in self._timers)
        return not self._running and not pending_timers and self._posted.empty()

    def _wait_time(self):
        live = [when for when, _, t in self._timers if not t.cancelled]
        if not live:
            return _POLL_S
        return min(_POLL_S, max(0.0, min(live) - time.monotonic()))

    def _run_due_timers(self):
        now = time.monotonic()
        while self._timers and self._timers[0][0] <= now:
            _, _, timer = heapq.heappop(self._timers)
            if not timer.cancelled:
                self._guarded(timer.callback)

    # --- signals -------------------------------------------------------------------------

    def _install_signal_handlers(self):
        if threading.current_thread() is not threading.main_thread():
            return None  # only the main thread may set handlers; the caller stops us then
        handler = lambda signum, frame: self._signals.append(signum)  # noqa: E731
        return {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}

    @staticmethod
    def _restore_signal_handlers(previous):
        for signum, old in (previous or {}).items():
            signal.signal(signum, old)

    def _handle_signals(self):
        while self._signals:
            signum = self._signals.pop(0)
            if signum == signal.SIGINT:
                if self.context.is_shutdown:
                    self._logger.warning('user interrupted with ctrl-c (SIGINT) again, ignoring...')
                    continue
                self._logger.warning('user interrupted with ctrl-c (SIGINT)')
            else:
                if self.context.is_shutdown:
                    continue
                self._logger.warning(
                    f'received {signal.Signals(signum).name}, stopping every process')
            self._begin_shutdown('signal', due_to_sigint=(signum == signal.SIGINT))

    # --- processes -----------------------------------------------------------------------

    def _spawn(self, proc):
        spec = proc.spec
        proc.child = ChildProcess(
            name=proc.label, cmd=spec.cmd, cwd=spec.cwd, env=spec.env, shell=spec.shell,
            emulate_tty=spec.emulate_tty, on_line=self._make_line_printer(proc),
            on_exit=lambda child, rc: self.call_soon(lambda: self._on_exit(proc, rc)))
        try:
            pid = proc.child.start()
        except OSError as e:
            proc.logger.error(f'exception occurred while executing process:\n{e}')
            self._return_code = 1
            return
        self._running.append(proc)
        proc.logger.info(f'process started with pid [{pid}]')

    @staticmethod
    def _make_line_printer(proc):
        # output='screen': both streams to the screen; 'log': both to launch.log and stderr
        # also to the screen (as ROS 2 does); 'both': both streams to both.
        mode = proc.spec.output
        to_screen = {'stdout': mode in ('screen', 'both'), 'stderr': True}
        to_log = mode != 'screen'

        def on_line(child, stream, line):
            launch_logging.write(f'[{proc.label}] {line}', screen=to_screen[stream], log=to_log)
        return on_line

    def _on_exit(self, proc, returncode):
        if proc in self._running:
            self._running.remove(proc)
        for timer in proc.timers:
            timer.cancel()
        pid = proc.child.pid
        if returncode == 0:
            proc.logger.info(f'process has finished cleanly [pid {pid}]')
        else:
            cmd = ' '.join(part for part in proc.spec.cmd if part.strip())
            proc.logger.error(
                f"process has died [pid {pid}, exit code {returncode}, cmd '{cmd}'].")
        spec = proc.spec
        if spec.on_exit is not None:
            for entity in spec.on_exit(returncode):
                self._guarded(self.visit, entity)
        if spec.respawn and not self.context.is_shutdown and not proc.stopping:
            self.call_later(spec.respawn_delay or 0.0, lambda: self._respawn(proc))

    def _respawn(self, proc):
        if not self.context.is_shutdown:
            proc.child = None
            self._spawn(proc)

    def _begin_shutdown(self, reason, due_to_sigint=False):
        if self.context.is_shutdown:
            return
        self.context.is_shutdown = True
        for _, _, timer in self._timers:
            if timer.cancel_on_shutdown:
                timer.cancel()
        for proc in list(self._running):
            self._stop(proc)

    def _stop(self, proc):
        """SIGINT now; SIGTERM and then SIGKILL if the process is still there after timeouts."""
        proc.stopping = True
        self._send(proc, signal.SIGINT)
        term_after = float(proc.spec.sigterm_timeout)
        kill_after = term_after + float(proc.spec.sigkill_timeout)
        template = ("process[{}] failed to terminate '{}' seconds after receiving '{}', "
                    "escalating to '{}'")

        def escalate(timeout_text, sent, signum):
            if proc in self._running:
                proc.logger.error(template.format(
                    proc.label, timeout_text, sent, signal.Signals(signum).name))
                self._send(proc, signum)

        # Worded as ROS 2 words them: '5' for SIGTERM, then the total, '10.0', for SIGKILL.
        proc.timers = [
            self.call_later(term_after, lambda: escalate(
                f'{term_after:g}', 'SIGINT', signal.SIGTERM), cancel_on_shutdown=False),
            self.call_later(kill_after, lambda: escalate(
                f'{kill_after}', 'SIGTERM', signal.SIGKILL), cancel_on_shutdown=False),
        ]

    def _send(self, proc, signum):
        proc.logger.info(
            f"sending signal '{signal.Signals(signum).name}' to process[{proc.label}]")
        proc.child.send_signal(signum)

    def _kill_leftovers(self):
        # Only reached with processes left when the loop itself failed: never leave them behind.
        for proc in list(self._running):
            proc.child.send_signal(signal.SIGKILL)
            proc.child.wait(timeout=5)
