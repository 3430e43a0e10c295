"""The demo asks policy_node which policy it runs (its parameters), with a deadline."""
import pathlib
import sys
from types import SimpleNamespace

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'rlp_policy_pkg'))

from rlp_policy_pkg.demo_run import Demo  # noqa: E402


def demo_on(executor, context):
    node = Node('demo', context=context)
    executor.add_node(node)
    return Demo(SimpleNamespace(rate=40.0, out='.'), executor, node)


@pytest.mark.parametrize('policy, model, name', [
    ('rl', '', 'rl'),                                     # the shipped model
    ('servo', '', 'servo'),
    ('servo', '/models/best.pt', 'servo'),                # model: only for rl
    ('rl', '/runs/imitation/best.pt', 'best'),            # named as load_policy names it
])
def test_the_policy_comes_from_policy_nodes_parameters(executor, context, policy, model, name):
    fake = Node('policy_node', context=context, parameter_overrides=[
        Parameter('policy', value=policy), Parameter('model', value=model)],
        automatically_declare_parameters_from_overrides=True)
    executor.add_node(fake)
    assert demo_on(executor, context).policy_name() == name


def test_a_silent_policy_node_is_a_clear_error(executor, context):
    demo = demo_on(executor, context)
    with pytest.raises(RuntimeError, match='timed out after 0.5 s waiting for '
                                           '/policy_node/get_parameters'):
        demo.policy_name(timeout=0.5)
