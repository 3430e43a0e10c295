"""Small helpers shared by the in-process rclpy tests: isolated contexts and deadlines."""
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor


def spin_until(executor, predicate, timeout=10.0):
    """Spin until predicate() is true; fail the test when the deadline passes first."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f'condition not reached within {timeout} s')
        executor.spin_once(timeout_sec=0.05)


@pytest.fixture
def context():
    ctx = Context()
    rclpy.init(context=ctx, args=[])
    yield ctx
    ctx.try_shutdown()


@pytest.fixture
def executor(context):
    ex = SingleThreadedExecutor(context=context)
    yield ex
    for node in ex.get_nodes():
        node.destroy_node()
    ex.shutdown()
