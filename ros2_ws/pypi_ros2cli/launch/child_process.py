"""One child process: started in its own process group, tied to our lifetime, output read by lines.

Why its own group: a Ctrl-C in the terminal then reaches only the launch process, which asks each
child to stop exactly once (SIGINT) and can later kill the child's whole group. Why
PR_SET_PDEATHSIG: if the launch process itself is killed (even with SIGKILL), the kernel signals
each child, so no node outlives it.
"""
import ctypes
import os
import pty
import signal
import subprocess
import threading

_PR_SET_PDEATHSIG = 1
try:
    # Loaded here, never in the forked child, where loading a library could deadlock.
    _libc = ctypes.CDLL(None, use_errno=True)
    _prctl = _libc.prctl
except (OSError, AttributeError):
    _prctl = None


def child_setup(*, new_process_group, death_signal=signal.SIGTERM):
    """Return a preexec_fn for Popen that ties the child to this process."""
    parent_pid = os.getpid()

    def preexec():
        if new_process_group:
            os.setpgid(0, 0)
        if _prctl is not None:
            _prctl(_PR_SET_PDEATHSIG, int(death_signal), 0, 0, 0)
            # The parent may have died between fork and prctl: then nobody would signal us.
            if os.getppid() != parent_pid:
                os._exit(1)
        # A parent that blocks signals to wait for them passes the mask on; undo that.
        signal.pthread_sigmask(signal.SIG_SETMASK, [])

    return preexec


class ChildProcess:
    """Run `cmd`, hand every output line to `on_line(child, stream, line)` and the exit code
    to `on_exit(child, returncode)`; both are called from helper threads."""

    def __init__(self, *, name, cmd, cwd=None, env=None, shell=False, emulate_tty=False,
                 on_line, on_exit):
        self.name = name
        self.cmd = list(cmd)
        self.cwd = cwd
        self.env = env
        self.shell = shell
        self.emulate_tty = emulate_tty
        self._on_line = on_line
        self._on_exit = on_exit
        self._popen = None
        self.returncode = None

    @property
    def pid(self):
        return self._popen.pid if self._popen else None

    @property
    def running(self):
        return self._popen is not None and self.returncode is None

    def start(self):
        readers = []
        if self.emulate_tty:
            # A pty makes the child line-buffer and colour its output as on a terminal.
            out_master, out_slave = pty.openpty()
            err_master, err_slave = pty.openpty()
            stdout, stderr = out_slave, err_slave
        else:
            stdout = stderr = subprocess.PIPE
        args = ' '.join(self.cmd) if self.shell else self.cmd
        self._popen = subprocess.Popen(
            args, cwd=self.cwd, env=self.env, shell=self.shell,
            stdin=subprocess.DEVNULL, stdout=stdout, stderr=stderr,
            preexec_fn=child_setup(new_process_group=True))
        if self.emulate_tty:
            os.close(out_slave)
            os.close(err_slave)
            streams = [('stdout', os.fdopen(out_master, 'rb', 0)),
                       ('stderr', os.fdopen(err_master, 'rb', 0))]
        else:
            streams = [('stdout', self._popen.stdout), ('stderr', self._popen.stderr)]
        for stream_name, pipe in streams:
            t = threading.Thread(target=self._pump, args=(stream_name, pipe),
                                 name=f'{self.name}-{stream_name}', daemon=True)
            t.start()
            readers.append(t)
        threading.Thread(target=self._wait, args=(readers,), name=f'{self.name}-wait',
                         daemon=True).start()
        return self._popen.pid

    def _pump(self, stream_name, pipe):
        try:
            for raw in iter(pipe.readline, b''):
                self._on_line(self, stream_name, raw.decode(errors='replace').rstrip('\r\n'))
        except OSError:
            pass  # a pty reports EIO once the child side is closed: that is the end of output
        finally:
            pipe.close()

    def _wait(self, readers):
        returncode = self._popen.wait()
        for t in readers:
            # A grandchild may keep the pipe open; do not wait for it forever.
            t.join(timeout=1.0)
        self.returncode = returncode
        self._on_exit(self, returncode)

    def wait(self, timeout=None):
        """Wait for the exit; return the exit code, or None on timeout."""
        try:
            return self._popen.wait(timeout=timeout) if self._popen else None
        except subprocess.TimeoutExpired:
            return None

    def send_signal(self, signum):
        """Signal the child; SIGKILL goes to its whole process group."""
        if self._popen is None:
            return
        try:
            if signum == signal.SIGKILL:
                os.killpg(self._popen.pid, signal.SIGKILL)
            elif self.returncode is None:
                self._popen.send_signal(signum)
        except (ProcessLookupError, PermissionError):
            pass  # already gone
