"""Image transport between two processes on loopback: the underlay vs raw Cyclone DDS.

For 96x96 and 640x480 rgb8 images: one-way latency (p50/p99) at 20 Hz with the sensor-data
QoS the camera uses, and the sustained rate with a reliable KEEP_ALL stream. The same is
measured for a plain cyclonedds-python writer/reader pair in the same run, so the underlay
is reported as a ratio to raw Cyclone DDS. Both processes read CLOCK_MONOTONIC, which Linux
shares between processes, to timestamp each frame.
"""
import os
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import parser, report  # noqa: E402

SIZES = {'96x96': (96, 96), '640x480': (640, 480)}
TOPIC = 'bench_image'


# -- raw Cyclone DDS: an Image type written by hand, as a plain DDS app would ------------
from cyclonedds.idl import IdlStruct, types  # noqa: E402
from cyclonedds.idl.annotations import final  # noqa: E402


@final
@dataclass
class RawTime(IdlStruct, typename='builtin_interfaces::msg::dds_::Time_'):
    sec: types.int32
    nanosec: types.uint32


@final
@dataclass
class RawHeader(IdlStruct, typename='std_msgs::msg::dds_::Header_'):
    stamp: RawTime
    frame_id: str


@final
@dataclass
class RawImage(IdlStruct, typename='sensor_msgs::msg::dds_::Image_'):
    header: RawHeader
    height: types.uint32
    width: types.uint32
    encoding: str
    is_bigendian: types.uint8
    step: types.uint32
    data: bytes


def raw_endpoint(kind, reliable_keep_all):
    from cyclonedds.pub import DataWriter
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    from rlp_underlay import dds
    dds.ensure_type_info(RawImage)
    participant = dds.create_participant(dds.domain_id_from_env())
    topic = Topic(participant, 'rt/raw_' + TOPIC, RawImage)
    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)) if reliable_keep_all
              else Policy.Reliability.BestEffort,
              Policy.History.KeepAll if reliable_keep_all else Policy.History.KeepLast(5),
              Policy.DataRepresentation(use_cdrv0_representation=True))
    endpoint = (DataWriter if kind == 'writer' else DataReader)(participant, topic, qos)
    return participant, endpoint


# -- the publishing child process --------------------------------------------------------

def child(stack, size, mode, count):
    width, height = SIZES[size]
    frame = np.random.default_rng(0).integers(0, 256, (height, width, 3), np.uint8).tobytes()
    period = 0.05 if mode == 'latency' else 0.0
    if stack == 'raw':
        _, writer = raw_endpoint('writer', mode == 'throughput')
        wait_until(lambda: writer.get_matched_subscriptions())

        def send():
            ns = time.monotonic_ns()
            writer.write(RawImage(
                header=RawHeader(stamp=RawTime(sec=ns // 10**9, nanosec=ns % 10**9),
                                  frame_id='bench'),
                height=height, width=width, encoding='rgb8', is_bigendian=0,
                step=width * 3, data=frame))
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
            msg = Image(height=height, width=width, encoding='rgb8', step=width * 3, data=frame)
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
    child_process = subprocess.Popen(
        [sys.executable, __file__, '--child', stack, size, mode, str(count)],
        stdin=subprocess.PIPE, text=True)
    arrivals = []
    try:
        if stack == 'raw':
            arrivals = receive_raw(child_process, mode, count)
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


def receive_raw(child_process, mode, count):
    from cyclonedds.core import ReadCondition, SampleState, ViewState, InstanceState, WaitSet
    from cyclonedds.internal import InvalidSample
    participant, reader = raw_endpoint('reader', mode == 'throughput')
    waitset = WaitSet(participant)
    waitset.attach(ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Any))
    wait_until(lambda: reader.get_matched_publications())
    go(child_process)
    arrivals = []
    deadline = time.monotonic() + 120
    while len(arrivals) < count and time.monotonic() < deadline:
        waitset.wait(100_000_000)
        for sample in reader.take(N=64):
            now = time.monotonic_ns()
            if not isinstance(sample, InvalidSample):
                stamp = sample.header.stamp
                arrivals.append((stamp.sec * 10**9 + stamp.nanosec, now))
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
        arrivals.append((msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
                         time.monotonic_ns()))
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
        stack, size, mode, count = sys.argv[2:6]
        child(stack, size, mode, int(count))
        return
    args = parser(__doc__.splitlines()[0]).parse_args()
    latency_frames = 60 if args.quick else 400
    throughput_frames = {'96x96': 1000 if args.quick else 5000,
                         '640x480': 200 if args.quick else 1000}
    figures = {}
    for size in SIZES:
        for stack in ('ros', 'raw'):
            lat, _, got = measure(stack, size, 'latency', latency_frames)
            _, rate, got_tp = measure(stack, size, 'throughput', throughput_frames[size])
            figures[f'{stack}_{size}'] = {
                'latency_p50_ms': float(np.percentile(lat, 50) * 1e3),
                'latency_p99_ms': float(np.percentile(lat, 99) * 1e3),
                'latency_frames': got, 'rate_msg_per_s': float(rate),
                'rate_frames': got_tp}
            print(f'{stack:>4} {size:>8}: p50 {figures[f"{stack}_{size}"]["latency_p50_ms"]:.3f} ms'
                  f'  p99 {figures[f"{stack}_{size}"]["latency_p99_ms"]:.3f} ms'
                  f'  {rate:,.0f} msg/s', flush=True)
        ros, raw = figures[f'ros_{size}'], figures[f'raw_{size}']
        figures[f'ratio_{size}'] = {
            'p99_latency_ros_over_raw': ros['latency_p99_ms'] / raw['latency_p99_ms'],
            'rate_raw_over_ros': raw['rate_msg_per_s'] / ros['rate_msg_per_s']}
    small = figures['ros_96x96']
    report('ros_image_latency', figures, f'{small["latency_p99_ms"]:.3f}', 'ms',
           f'96x96 p99 one-way at 20 Hz; {small["rate_msg_per_s"]:,.0f} msg/s sustained; '
           f'{figures["ratio_96x96"]["p99_latency_ros_over_raw"]:.2f}x raw p99, '
           f'640x480 {figures["ros_640x480"]["rate_msg_per_s"]:,.0f} msg/s')


if __name__ == '__main__':
    main()
