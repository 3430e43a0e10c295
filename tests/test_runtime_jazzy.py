"""The runtime is the real ROS 2 Jazzy, and every executable is written for it.

Jazzy's rclpy (7.1.x) has no context-manager forms: rclpy.init() returns None and Node has no
__enter__, so `with rclpy.init():` or `with SomeNode() as node:` kill a node at start-up.
"""
import ast
import importlib
import pathlib

import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node

REPO = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ('rlp_sim_pkg', 'rlp_perception_pkg', 'rlp_policy_pkg', 'rlp_driver_pkg')


def console_scripts(package):
    """'name = module:function' entries of the package's setup.py, read without running it."""
    tree = ast.parse((REPO / package / 'setup.py').read_text())
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, 'id', None) == 'setup':
            for keyword in call.keywords:
                if keyword.arg == 'entry_points':
                    return ast.literal_eval(keyword.value)['console_scripts']
    raise AssertionError(f'{package}/setup.py has no entry_points')


ENTRY_POINTS = [(package, line) for package in PACKAGES for line in console_scripts(package)]


def project_python_files():
    skip = {'.venv', 'build', 'install', 'log', '.git'}
    for path in REPO.rglob('*.py'):
        if not skip.intersection(path.relative_to(REPO).parts):
            yield path


def test_rclpy_and_the_messages_are_not_ours():
    import rcl_interfaces.msg
    import sensor_msgs.msg
    import std_msgs.msg
    for module in (rclpy, std_msgs.msg, sensor_msgs.msg, rcl_interfaces.msg):
        path = pathlib.Path(module.__file__).resolve()
        assert REPO not in path.parents or '.venv' in path.parts, path
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module('rlp_underlay')


def test_jazzy_init_returns_none_and_nodes_are_not_context_managers():
    # What the executables below must not rely on (Rolling has both).
    context = Context()
    try:
        assert rclpy.init(context=context, args=[]) is None
        node = Node('jazzy_api_probe', context=context)
        assert not hasattr(node, '__enter__')
        node.destroy_node()
    finally:
        context.try_shutdown()


@pytest.mark.parametrize('package,entry', ENTRY_POINTS, ids=[e for _, e in ENTRY_POINTS])
def test_every_executable_imports_and_has_its_main(package, entry):
    name, _, target = (part.strip() for part in entry.partition('='))
    module_name, _, function = target.partition(':')
    assert module_name.startswith(package + '.'), entry
    module = importlib.import_module(module_name)
    assert callable(getattr(module, function)), entry


def node_classes(trees):
    """'Node' and every class of ours that derives from it (directly, as our nodes do)."""
    names = {'Node'}
    for tree in trees:
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef) and any(
                    ast.unparse(base).split('.')[-1] == 'Node' for base in node.bases):
                names.add(node.name)
    return names


def _context_manager_misuse(tree, classes):
    """`with rclpy.init(...)`, `with create_node(...)` and `with <a Node class>(...)`."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.With, ast.AsyncWith)):
            for item in node.items:
                call = item.context_expr
                if not isinstance(call, ast.Call):
                    continue
                name = ast.unparse(call.func)
                last = name.split('.')[-1]
                if name in ('rclpy.init', 'init') or last == 'create_node' or last in classes:
                    found.append(f'line {node.lineno}: with {name}(...)')
    return found


def test_the_static_check_finds_context_manager_use():
    sample = ast.parse('class SimNode(Node):\n    pass\n\n'
                       'with rclpy.init(args=args):\n    with SimNode() as node:\n        pass\n')
    assert len(_context_manager_misuse(sample, node_classes([sample]))) == 2


def test_no_code_uses_init_or_a_node_as_a_context_manager():
    trees = {path: ast.parse(path.read_text()) for path in project_python_files()}
    classes = node_classes(trees.values())
    assert {'SimNode', 'PerceptionNode', 'PolicyNode', 'DriverNode', 'CameraNode'} <= classes
    misuse = {str(path.relative_to(REPO)): found for path, tree in trees.items()
              if (found := _context_manager_misuse(tree, classes))}
    assert not misuse
