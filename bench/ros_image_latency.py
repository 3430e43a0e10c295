"""Image transport between two processes on loopback: real rclpy vs a plain socket pair.

For 96x96 and 640x480 rgb8 images: one-way latency (p50/p99) at 20 Hz with the sensor-data
QoS the camera uses, and the sustained rate with a reliable KEEP_ALL stream, over the real
Jazzy rclpy and rmw_fastrtps_cpp with the project's loopback profile. The baseline, measured in
the same run, sends the same bytes (an 8-byte stamp, then the pixels) through a Unix stream
socket pair; ROS is reported as a ratio to it. Both processes read CLOCK_MONOTONIC, which
Linux shares between processes, to timestamp each frame.

Image.data is filled with an array.array('B', ...) (fast: the generated setter takes it as it
is) and read with np.frombuffer(msg.data, np.uint8); bytes would be checked element by
element under ROS_PYTHON_CHECK_FIELDS=1 (109 ms for 640x480, measured).
"""
import array
import os
import socket
import struct
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import parser, report  # noqa: E402

SIZES = {'96x96': (96, 96), '640x480': (640, 480)}
TOPIC = 'bench_image'
STAMP = struct.Struct('<q')   # the socket baseline's header: monotonic ns


# -- the publishing child process --------------------------------------------------------

def child(stack, size, mode, count, sock_fd):
    width, height = SIZES[size]
    frame = np.random.default_rng(0).integers(0, 256, (height, width, 3), np.uint8).tobytes()
    period = 0.05 if mode == 'latency' else 0.0
    if stack == 'socket':
        sock = socket.socket(fileno=sock_fd)

        def send():
            sock.sendall(STAMP.pack(time.monotonic_ns()) + frame)
    else:
        import rclpy
        from rclpy.qos import HistoryPolicy, QoSProfile, qos_profile_sensor_data
        from sensor_msgs.msg import Image
        rclpy.init(args=[])
        node = rclpy.create_node('bench_camera')
        qos = (QoSProfile(history=HistoryPolicy.KEEP_ALL) if mode == 'throughput'
               else qos_profile_sensor_data)
        pub = node.create_publisher(Image, TOPIC, qos)
        wait_until(lambda: pub.get_subscription_count())

        def send():
            msg = Image(height=height, width=width, encoding='rgb8', step=width * 3)
            msg.data = array.array('B', frame)
            ns = time.monotonic_ns()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 10**9)
            pub.publish(msg)
    sys.stdin.readline()   # the parent says "go" once its reader is ready
    next_send = time.monotonic()
    for _ in range(count):
        send()
        if period:
            next_send += period
            time.sleep(max(0.0, next_send - time.monotonic()))
    sys.stdin.readline()   # hold the writer until the parent has everything


def wait_until(predicate, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise SystemExit('bench: no match between the two processes')
        time.sleep(0.005)


# -- the receiving parent ----------------------------------------------------------------

def measure(stack, size, mode, count):
    """Receive `count` frames from a child publisher: latencies (s) and the rate (msg/s)."""
    ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    child_process = subprocess.Popen(
        [sys.executable, __file__, '--child', stack, size, mode, str(count),
         str(theirs.fileno())], stdin=subprocess.PIPE, text=True, pass_fds=[theirs.fileno()])
    theirs.close()
    arrivals = []
    try:
        if stack == 'socket':
            arrivals = receive_socket(child_process, ours, size, count)
        else:
            arrivals = receive_ros(child_process, mode, count)
    finally:
        try:
            child_process.stdin.write('done\n')
            child_process.stdin.flush()
        except BrokenPipeError:
            pass
        child_process.wait(timeout=30)
    latencies = np.array([(arrive - sent) / 1e9 for sent, arrive in arrivals])
    span = (arrivals[-1][1] - arrivals[0][1]) / 1e9 if len(arrivals) > 1 else float('nan')
    rate = (len(arrivals) - 1) / span if span > 0 else float('nan')
    return latencies, rate, len(arrivals)


def go(child_process):
    child_process.stdin.write('go\n')
    child_process.stdin.flush()


def receive_socket(child_process, sock, size, count):
    width, height = SIZES[size]
    length = STAMP.size + width * height * 3
    buffer = bytearray(length)
    go(child_process)
    arrivals = []
    for _ in range(count):
        view, got = memoryview(buffer), 0
        while got < length:
            n = sock.recv_into(view[got:])
            if not n:
                return arrivals
            got += n
        now = time.monotonic_ns()
        pixels = np.frombuffer(buffer, np.uint8, offset=STAMP.size)   # as a viewer would
        assert pixels.size == width * height * 3
        arrivals.append((STAMP.unpack_from(buffer)[0], now))
    sock.close()
    return arrivals


def receive_ros(child_process, mode, count):
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import Image
    context = Context()
    rclpy.init(args=[], context=context)
    node = rclpy.create_node('bench_viewer', context=context)
    arrivals = []

    def on_image(msg):
        now = time.monotonic_ns()
        pixels = np.frombuffer(msg.data, np.uint8)   # no copy: data is an array.array('B')
        assert pixels.size == msg.height * msg.step
        arrivals.append((msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec, now))
    qos = (QoSProfile(history=HistoryPolicy.KEEP_ALL) if mode == 'throughput'
           else qos_profile_sensor_data)
    sub = node.create_subscription(Image, TOPIC, on_image, qos)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    wait_until(lambda: sub.get_publisher_count())
    go(child_process)
    deadline = time.monotonic() + 120
    while len(arrivals) < count and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    node.destroy_node()
    context.try_shutdown()
    return arrivals


def main():
    if len(sys.argv) > 1 and sys.argv[1] == '--child':
        stack, size, mode, count, sock_fd = sys.argv[2:7]
        child(stack, size, mode, int(count), int(sock_fd))
        return
    args = parser(__doc__.splitlines()[0]).parse_args()
    latency_frames = 60 if args.quick else 400
    throughput_frames = {'96x96': 1000 if args.quick else 5000,
                         '640x480': 200 if args.quick else 1000}
    figures = {}
    for size in SIZES:
        for stack in ('ros', 'socket'):
            lat, _, got = measure(stack, size, 'latency', latency_frames)
            _, rate, got_tp = measure(stack, size, 'throughput', throughput_frames[size])
            figures[f'{stack}_{size}'] = {
                'latency_p50_ms': float(np.percentile(lat, 50) * 1e3),
                'latency_p99_ms': float(np.percentile(lat, 99) * 1e3),
                'latency_frames': got, 'rate_msg_per_s': float(rate),
                'rate_frames': got_tp}
            print(f'{stack:>6} {size:>8}: p50 {figures[f"{stack}_{size}"]["latency_p50_ms"]:.3f} ms'
                  f'  p99 {figures[f"{stack}_{size}"]["latency_p99_ms"]:.3f} ms'
                  f'  {rate:,.0f} msg/s', flush=True)
        ros, base = figures[f'ros_{size}'], figures[f'socket_{size}']
        figures[f'ratio_{size}'] = {
            'p99_latency_ros_over_socket': ros['latency_p99_ms'] / base['latency_p99_ms'],
            'rate_socket_over_ros': base['rate_msg_per_s'] / ros['rate_msg_per_s']}
    small = figures['ros_96x96']
    report('ros_image_latency', figures, f'{small["latency_p99_ms"]:.3f}', 'ms',
           f'96x96 p99 one-way at 20 Hz; {small["rate_msg_per_s"]:,.0f} msg/s sustained; '
           f'{figures["ratio_96x96"]["p99_latency_ros_over_socket"]:.2f}x the socket pair\'s p99, '
           f'640x480 {figures["ros_640x480"]["rate_msg_per_s"]:,.0f} msg/s')


if __name__ == '__main__':
    main()
