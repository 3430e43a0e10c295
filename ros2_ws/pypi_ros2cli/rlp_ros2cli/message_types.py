"""Finding message classes by name and by what the graph says a topic carries."""
import rclpy
from .message_yaml import get_message

from .cli_node import wait_until


def message_class(type_name):
    """The class of 'pkg/msg/Type' (or 'pkg/Type'); RuntimeError with ROS 2's wording."""
    try:
        return get_message(type_name)
    except (AttributeError, ModuleNotFoundError, ValueError, ImportError):
        raise RuntimeError('The passed message type is invalid')


def topic_types(node, topic_name):
    for name, types in node.get_topic_names_and_types():
        if name == topic_name:
            return types
    return None


def _class_for_topic(node, topic_name):
    types = topic_types(node, topic_name)
    if not types:
        return None
    if len(types) > 1:
        raise RuntimeError(
            "Cannot echo topic '{}', as it contains more than one type: [{}]".format(
                topic_name, ', '.join(types)))
    try:
        return get_message(types[0])
    except (AttributeError, ModuleNotFoundError, ValueError, ImportError):
        raise RuntimeError(f"The message type '{types[0]}' is invalid")


def wait_for_topic_class(node, topic_name, timeout=None):
    """The topic's message class, waiting (with ROS 2's warning) until the topic appears."""
    found = _class_for_topic(node, topic_name)
    if found is not None:
        return found
    print(f'WARNING: topic [{topic_name}] does not appear to be published yet', flush=True)
    return wait_until(node, lambda: rclpy.ok() and _class_for_topic(node, topic_name),
                      timeout=timeout) or None


def expand_topic_name(name):
    """ROS 2's CLI takes 'chatter' as '/chatter'."""
    return name if name.startswith('/') else '/' + name
