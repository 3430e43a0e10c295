"""Support for the ros2 CLI and launch tests (holds no tests): run `ros2 ...` as processes.

Every process is started through the `ros2_process` fixture, which kills it and everything it
started when the test ends, pass or fail. Output is read by a thread; tests wait for lines
with deadlines, never with fixed sleeps.
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time

import psutil
import pytest


def ros2_executable():
    found = shutil.which('ros2')
    return found or os.path.join(os.path.dirname(sys.executable), 'ros2')


def run_ros2(*args, env=None, timeout=60):
    """Run a ros2 command to completion; return the CompletedProcess (text output)."""
    return subprocess.run([ros2_executable(), *args], capture_output=True, text=True,
                          env=_env(env), timeout=timeout)


def _env(extra):
    env = dict(os.environ)  # carries the DDS profile / ROS_DOMAIN_ID from conftest.py
    env['PYTHONUNBUFFERED'] = '1'
    env.update(extra or {})
    return env


class RunningProcess:
    """A started command whose merged stdout/stderr lines are collected as they come."""

    def __init__(self, cmd, env=None):
        self.cmd = cmd
        self.popen = subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, env=_env(env), start_new_session=True)
        self.lines = []
        self._changed = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    @property
    def pid(self):
        return self.popen.pid

    @property
    def output(self):
        with self._changed:
            return '\n'.join(self.lines)

    def _read(self):
        for line in self.popen.stdout:
            with self._changed:
                self.lines.append(line.rstrip('\n'))
                self._changed.notify_all()
        with self._changed:
            self._changed.notify_all()

    def wait_for_line(self, pattern, timeout=20.0, start=0):
        """Return the first line (from index `start`) matching the regex; fail at the deadline."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        with self._changed:
            while True:
                for line in self.lines[start:]:
                    if regex.search(line):
                        return line
                left = deadline - time.monotonic()
                if left <= 0 or (self.popen.poll() is not None and not self._reader.is_alive()):
                    output = textwrap.indent('\n'.join(self.lines), '  ')
                    pytest.fail(f'no line matching {pattern!r} within {timeout} s from '
                                f'{self.cmd}; output:\n{output}')
                self._changed.wait(min(left, 0.1))

    def descendants(self):
        try:
            return psutil.Process(self.pid).children(recursive=True)
        except psutil.NoSuchProcess:
            return []

    def send_signal(self, signum):
        self.popen.send_signal(signum)

    def wait(self, timeout=20.0):
        """The exit code; fail the test if the process is still running at the deadline."""
        try:
            code = self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            pytest.fail(f'{self.cmd} still running after {timeout} s; output:\n{self.output}')
        self._reader.join(timeout=5)
        return code

    def kill_all(self):
        """Kill the process and everything below it (used by the fixture finalizer)."""
        victims = self.descendants()
        if self.popen.poll() is None:
            victims.append(psutil.Process(self.pid))
        for p in victims:
            try:
                p.kill()
            except psutil.NoSuchProcess:
                pass
        psutil.wait_procs(victims, timeout=10)
        try:
            self.popen.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass


def wait_gone(processes, timeout=20.0):
    """Fail unless every psutil.Process in `processes` has exited before the deadline."""
    gone, alive = psutil.wait_procs(processes, timeout=timeout)
    alive = [p for p in alive if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert not alive, f'processes left behind: {[(p.pid, p.cmdline()) for p in alive]}'


@pytest.fixture
def ros2_process():
    """start(*ros2_args, env=None) -> RunningProcess; all are killed when the test ends."""
    started = []

    def start(*args, env=None, program=None):
        proc = RunningProcess([program or ros2_executable(), *args], env=env)
        started.append(proc)
        return proc

    yield start
    for proc in started:
        proc.kill_all()


def make_fake_package(prefix, name, *, executables=None, share_files=None):
    """Install an ament package by hand under `prefix`: marker, share files, lib executables."""
    index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    index.mkdir(parents=True, exist_ok=True)
    (index / name).write_text('')
    share = prefix / 'share' / name
    share.mkdir(parents=True, exist_ok=True)
    (share / 'package.xml').write_text(f'<package format="3"><name>{name}</name></package>\n')
    for relative, text in (share_files or {}).items():
        path = share / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    lib = prefix / 'lib' / name
    lib.mkdir(parents=True, exist_ok=True)
    for exe, text in (executables or {}).items():
        path = lib / exe
        path.write_text(text)
        path.chmod(0o755)
    return prefix


def prefix_env(prefix):
    """An environment where `prefix` comes first in AMENT_PREFIX_PATH."""
    rest = os.environ.get('AMENT_PREFIX_PATH', '')
    return {'AMENT_PREFIX_PATH': os.pathsep.join(p for p in (str(prefix), rest) if p)}


def python_script(body):
    """An executable script run by this interpreter (so it sees the same packages)."""
    return f'#!{sys.executable}\n' + textwrap.dedent(body)


@pytest.fixture(scope='session')
def chatter_env(tmp_path_factory):
    """An environment with package `chatter` installed: executables talker and listener
    (chatter_nodes.py), the ros2 command's tests' stand-ins for a user's nodes."""
    prefix = tmp_path_factory.mktemp('chatter_prefix')
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'chatter_nodes.py')
    make_fake_package(prefix, 'chatter', executables={
        name: python_script(f'''
            import runpy, sys
            sys.argv = [{script!r}, {name!r}, *sys.argv[1:]]
            runpy.run_path({script!r}, run_name='__main__')
            ''') for name in ('talker', 'listener')})
    return prefix_env(prefix)


SIGINT = signal.SIGINT
