"""`ros2 run PKG EXE [args]`: run a package's executable, forwarding signals and its exit code.

The child stays in our process group, so a terminal's Ctrl-C reaches it directly (as with
ROS 2's ros2 run). A signal sent to this process alone (kill, a test, a supervisor) is
forwarded, and the kernel stops the child if this process dies.
"""
import argparse
import shlex
import signal
import subprocess

from ament_index_python.packages import PackageNotFoundError
from launch.child_process import child_setup

from .executables import MultipleExecutables, get_executable_path

MSG_PREFIX = '[ros2run]'
_FORWARDED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT)


def add_arguments(parser):
    parser.add_argument(
        '--prefix', metavar='PREFIX',
        help='Prefix command, which should go before the executable. Command must be wrapped '
             "in quotes if it contains spaces (e.g. --prefix 'gdb -ex run --args').")
    parser.add_argument('package_name', help='Name of the ROS package')
    parser.add_argument('executable_name', help='Name of the executable')
    parser.add_argument('argv', nargs=argparse.REMAINDER,
                        help='Pass arbitrary arguments to the executable')


def main(args):
    try:
        path = get_executable_path(
            package_name=args.package_name, executable_name=args.executable_name)
    except PackageNotFoundError:
        return f"Package '{args.package_name}' not found"
    except MultipleExecutables as e:
        return 'Multiple executables found:' + ''.join(f'\n- {p}' for p in e.paths)
    if path is None:
        return 'No executable found'
    prefix = shlex.split(args.prefix) if args.prefix is not None else []
    return run_executable(path=path, argv=args.argv, prefix=prefix)


def run_executable(*, path, argv, prefix=()):
    # Block the signals first and collect them with sigtimedwait: siginfo tells a terminal's
    # Ctrl-C (the child got it too) from a kill() aimed at us alone (forward it).
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, _FORWARDED)
    try:
        process = subprocess.Popen(
            [*prefix, path, *argv], preexec_fn=child_setup(new_process_group=False))
        while process.poll() is None:
            info = signal.sigtimedwait(_FORWARDED, 0.1)
            if info is not None and info.si_code <= 0:  # SI_USER, SI_QUEUE, SI_TKILL: kill()
                process.send_signal(info.si_signo)
        returncode = process.returncode
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
    if returncode != 0:
        if returncode < 0 and -returncode in signal.valid_signals():
            print(MSG_PREFIX, signal.strsignal(-returncode))
        else:
            print(MSG_PREFIX, f'Process exited with failure {returncode}')
    return returncode
