"""ROS name rules: validation, expansion of relative and private names, remapping."""
import re

from rclpy.exceptions import (InvalidNamespaceException, InvalidNodeNameException,
                              InvalidServiceNameException, InvalidTopicNameException)

_TOKEN = re.compile(r'^[A-Za-z_][A-Za-z0-9_]*$')


def validate_node_name(name):
    if not name:
        raise InvalidNodeNameException(name, 'node name must not be empty', 0)
    if not _TOKEN.match(name):
        bad = next((i for i, c in enumerate(name) if not (c.isalnum() or c == '_')), 0)
        reason = ('node name must not start with a number' if name[0].isdigit()
                  else 'node name must not contain characters other than alphanumerics or \'_\'')
        raise InvalidNodeNameException(name, reason, bad)


def normalize_namespace(namespace):
    namespace = namespace or ''
    if not namespace.startswith('/'):
        namespace = '/' + namespace
    if len(namespace) > 1 and namespace.endswith('/'):
        namespace = namespace.rstrip('/') or '/'
    for token in namespace.split('/')[1:]:
        if namespace != '/' and not _TOKEN.match(token):
            raise InvalidNamespaceException(
                namespace, 'namespace must contain only alphanumerics, \'_\' or \'/\' separated '
                'tokens not starting with a number', max(namespace.find(token), 0))
    return namespace


def expand_name(name, node_name, namespace, *, service=False):
    """The fully qualified form of a topic or service name (rcl_expand_topic_name)."""
    error = InvalidServiceNameException if service else InvalidTopicNameException
    if not name:
        raise error(name, 'topic name must not be empty', 0)
    name = name.replace('{node}', node_name).replace('{ns}', namespace)
    if name.startswith('~'):
        base = namespace.rstrip('/') + '/' + node_name
        name = base + name[1:]
    elif not name.startswith('/'):
        name = namespace.rstrip('/') + '/' + name
    if name != '/' and name.endswith('/'):
        raise error(name, 'topic name must not end with a forward slash', len(name) - 1)
    for token in name.split('/')[1:]:
        if not _TOKEN.match(token):
            raise error(name, 'topic name token must be alphanumeric or \'_\' and not start '
                        'with a number', max(name.find(token), 0))
    return name


def remap_name(fq_name, rules, node_name, namespace):
    """Apply the first matching `from:=to` rule (each rule already node-filtered)."""
    for rule_node, src, dst in rules:
        if rule_node is not None and rule_node != node_name:
            continue
        if src.startswith('__'):
            continue
        try:
            if expand_name(src, node_name, namespace) == fq_name:
                return expand_name(dst, node_name, namespace)
        except Exception:
            continue
    return fq_name


def topic_to_dds(fq_name):
    return 'rt' + fq_name


def service_to_dds(fq_name):
    return 'rq' + fq_name + 'Request', 'rr' + fq_name + 'Reply'


def dds_type_to_ros(dds_type_name):
    """`std_msgs::msg::dds_::String_` -> `std_msgs/msg/String`; None if not a ROS type name."""
    parts = dds_type_name.split('::')
    if len(parts) != 4 or parts[2] != 'dds_' or not parts[3].endswith('_'):
        return None
    return f'{parts[0]}/{parts[1]}/{parts[3][:-1]}'
