"""Processes that ignore SIGINT (and one also SIGTERM), to test the SIGTERM/SIGKILL escalation."""
import sys

from launch import LaunchDescription
from launch.actions import ExecuteProcess

# Prints 'ready' once its signal dispositions are set, then waits forever.
IGNORE = ('import signal, sys, time\n'
          'for name in sys.argv[1:]:\n'
          '    signal.signal(getattr(signal, name), signal.SIG_IGN)\n'
          'print("ready", flush=True)\n'
          'while True:\n'
          '    time.sleep(1)\n')


def generate_launch_description():
    return LaunchDescription([
        ExecuteProcess(cmd=[sys.executable, '-c', IGNORE, 'SIGINT'], name='no_sigint',
                       output='screen', sigterm_timeout='1', sigkill_timeout='1'),
        ExecuteProcess(cmd=[sys.executable, '-c', IGNORE, 'SIGINT', 'SIGTERM'],
                       name='no_sigterm', output='screen', sigterm_timeout='1',
                       sigkill_timeout='1'),
        ExecuteProcess(cmd=['sleep', '1000'], output='screen'),
    ])
