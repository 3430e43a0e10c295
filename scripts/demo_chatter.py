"""`make demo` until the tracing graph exists: a talker and a listener as two ROS 2 processes.

Starts `ros2 run rlp_sim_pkg talker` and `ros2 run rlp_perception_pkg listener`, shows what
the listener hears until it has heard five messages, then stops both with Ctrl-C (SIGINT),
as a user would, and exits 0.
"""
import signal
import subprocess
import sys
import time

HEARD = 5
DEADLINE_S = 60


def main():
    talker = subprocess.Popen(['ros2', 'run', 'rlp_sim_pkg', 'talker', '--ros-args',
                               '-p', 'rate:=5.0'])
    listener = subprocess.Popen(['ros2', 'run', 'rlp_perception_pkg', 'listener'],
                                stderr=subprocess.PIPE, text=True)
    heard = 0
    deadline = time.monotonic() + DEADLINE_S
    try:
        for line in listener.stderr:
            sys.stderr.write(line)
            heard += 'I heard' in line
            if heard >= HEARD or time.monotonic() > deadline:
                break
    finally:
        for process in (talker, listener):
            process.send_signal(signal.SIGINT)
        for process in (talker, listener):
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
    print(f'demo: the listener heard {heard} messages from the talker')
    return 0 if heard >= HEARD else 1


if __name__ == '__main__':
    sys.exit(main())
