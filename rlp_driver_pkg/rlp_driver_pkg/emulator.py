"""Finding, starting and stopping the board emulator (firmware/emulator, built by cmake).

`rlp_board_emulator` (console script) execs the built binary; BoardEmulator runs it as a
child process for tests and benchmarks.
"""
import os
import pathlib
import re
import select
import subprocess
import sys
import threading
import time

ENV_VAR = 'RLP_BOARD_EMULATOR'
BUILD_HINT = ('build it with `make test`, or `cmake -S rlp_driver_pkg/firmware -B '
              'rlp_driver_pkg/firmware/build && cmake --build rlp_driver_pkg/firmware/build`, '
              f'or point {ENV_VAR} at the binary')


class EmulatorNotFound(RuntimeError):
    pass


def find_binary():
    """The emulator binary: $RLP_BOARD_EMULATOR, else the cmake build beside this package's source."""
    override = os.environ.get(ENV_VAR)
    if override:
        if os.access(override, os.X_OK):
            return override
        raise EmulatorNotFound(f'{ENV_VAR}={override} is not an executable file')
    # resolve(): a colcon --symlink-install or a pip -e install still leads back to the source tree.
    source = pathlib.Path(__file__).resolve().parent.parent
    binary = source / 'firmware' / 'build' / 'rlp_board_emulator'
    if os.access(binary, os.X_OK):
        return str(binary)
    raise EmulatorNotFound(f'rlp_board_emulator is not built ({binary} missing): {BUILD_HINT}')


def main(argv=None):
    """Console script: run the emulator with the given arguments."""
    try:
        binary = find_binary()
    except EmulatorNotFound as e:
        print(f'rlp_board_emulator: {e}', file=sys.stderr)
        return 1
    args = sys.argv[1:] if argv is None else argv
    os.execv(binary, [binary, *args])


LASER_LINE = re.compile(rb'laser (on|off) at (\d+) ms')


class BoardEmulator:
    """The emulator as a child process; `port` is the pty (or the --link path) to open.

    watch_laser=True runs it with -v and records every change of its laser output, the
    ground truth for safety tests: `laser_events` holds (host monotonic s, on, board ms).
    """

    def __init__(self, *args, link=None, watch_laser=False):
        self.args = list(args) + (['-v'] if watch_laser else [])
        self.link = str(link) if link else None
        self.watch_laser = watch_laser
        self.laser_events = []
        self.proc = None
        self.pty = None
        self._watcher = None

    @property
    def laser(self):
        """The emulated laser output now (as far as its log has been read)."""
        return bool(self.laser_events) and self.laser_events[-1][1]

    @property
    def port(self):
        return self.link or self.pty

    def start(self, timeout=5.0):
        cmd = [find_binary(), *self.args] + (['--link', self.link] if self.link else [])
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stdin=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE if self.watch_laser else None)
        self.pty = self._first_line(timeout)
        if self.watch_laser:
            self._watcher = threading.Thread(target=self._watch, name='laser-log', daemon=True)
            self._watcher.start()
        return self

    def _watch(self):
        for line in self.proc.stderr:
            match = LASER_LINE.search(line)
            if match:
                self.laser_events.append((time.monotonic(), match[1] == b'on', int(match[2])))
            else:
                sys.stderr.buffer.write(line)

    def _first_line(self, timeout):
        deadline = time.monotonic() + timeout
        fd = self.proc.stdout.fileno()
        line = b''
        while not line.endswith(b'\n'):
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                self.stop()
                raise RuntimeError('rlp_board_emulator printed no pty path in time')
            chunk = os.read(fd, 256)
            if not chunk:
                code = self.proc.wait()
                raise RuntimeError(f'rlp_board_emulator exited with code {code} before starting')
            line += chunk
        return line.decode().strip()

    def kill(self):
        """Ends it abruptly, as a crash or an unplugged board would."""
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def stop(self, timeout=3.0):
        """SIGTERM and wait; SIGKILL if it does not go. Returns the exit code."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc.stdout.close()
        if self._watcher:
            self._watcher.join(2.0)
            self.proc.stderr.close()
        return self.proc.returncode

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
