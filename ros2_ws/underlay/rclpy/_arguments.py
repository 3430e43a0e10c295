"""`--ros-args` command-line parsing, as rcl does it."""
import fnmatch
import re

import yaml

_ROS_ARGS = '--ros-args'
_END = '--'


class RosArgumentError(ValueError):
    """A malformed `--ros-args` section; the message is one line for the user."""


class RosArguments:
    """What a `--ros-args ... [--]` section said."""

    def __init__(self):
        self.remaps = []          # (node_name or None, from, to)
        self.params = []          # (node_name or None, name, value)
        self.params_files = []    # parsed YAML documents
        self.log_levels = []      # (logger name or None, level string)
        self.enclave = None

    def extend(self, other):
        self.remaps += other.remaps
        self.params += other.params
        self.params_files += other.params_files
        self.log_levels += other.log_levels
        self.enclave = other.enclave or self.enclave


def split_ros_args(args):
    """Split argv into (ros argument tokens, the rest) the way rcl does."""
    ros, rest = [], []
    in_ros = False
    for arg in args:
        if arg == _ROS_ARGS:
            in_ros = True
        elif in_ros and arg == _END:
            in_ros = False
        elif in_ros:
            ros.append(arg)
        else:
            rest.append(arg)
    return ros, rest


def remove_ros_args(args):
    return split_ros_args(args)[1]


def _rule(text, flag):
    node, sep, rest = text.partition(':')
    if sep and rest.startswith('='):   # "name:=value": no node prefix
        node, rest = None, text
    elif not sep:
        node, rest = None, text
    src, sep, dst = rest.partition(':=')
    if not sep or not src or (dst == '' and flag != '-p'):
        kind = 'parameter override' if flag == '-p' else 'remap'
        raise RosArgumentError(f"Couldn't parse {kind} rule: '{flag} {text}'. "
                               "Expected 'name:=value'")
    return node, src, dst


def parse_value(text):
    """A parameter value as rcl reads it: YAML scalars and lists."""
    try:
        value = yaml.safe_load(text) if text != '' else ''
    except yaml.YAMLError:
        value = text
    if isinstance(value, (dict,)) or value is None and text.strip() not in ('', '~', 'null'):
        return text
    return value


def parse_ros_args(tokens):
    parsed = RosArguments()
    it = iter(tokens)
    for flag in it:
        if flag in ('-r', '--remap', '-p', '--param', '--params-file', '--log-level', '-e',
                    '--enclave', '--log-config-file'):
            try:
                value = next(it)
            except StopIteration:
                raise RosArgumentError(f"Couldn't parse trailing '{flag}' flag. "
                                       'No argument given.') from None
            if flag in ('-r', '--remap'):
                parsed.remaps.append(_rule(value, '-r'))
            elif flag in ('-p', '--param'):
                node, name, text = _rule(value, '-p')
                parsed.params.append((node, name, parse_value(text)))
            elif flag == '--params-file':
                parsed.params_files.append(load_params_file(value))
            elif flag == '--log-level':
                logger, sep, level = value.rpartition(':=')
                parsed.log_levels.append((logger if sep else None, level))
            elif flag in ('-e', '--enclave'):
                parsed.enclave = value
        elif flag in ('--enable-rosout-logs', '--disable-rosout-logs', '--enable-stdout-logs',
                      '--disable-stdout-logs', '--enable-external-lib-logs',
                      '--disable-external-lib-logs'):
            continue
        else:
            raise RosArgumentError(f"Found unknown ROS argument '{flag}'")
    return parsed


def load_params_file(path):
    try:
        with open(path) as f:
            document = yaml.safe_load(f) or {}
    except OSError as e:
        raise RosArgumentError(f"Couldn't open parameters file '{path}': {e.strerror}") from None
    except yaml.YAMLError as e:
        raise RosArgumentError(f"Couldn't parse parameters file '{path}': "
                               f"{str(e).splitlines()[0]}") from None
    if not isinstance(document, dict):
        raise RosArgumentError(f"Parameters file '{path}' is not a mapping of node names")
    for node, body in document.items():
        if not isinstance(body, dict) or 'ros__parameters' not in body:
            raise RosArgumentError(f"Parameters file '{path}': node '{node}' has no "
                                   "'ros__parameters' key")
    return document


def _flatten(prefix, value, out):
    if isinstance(value, dict):
        for key, sub in value.items():
            _flatten(f'{prefix}.{key}' if prefix else str(key), sub, out)
    else:
        out[prefix] = value


def _node_pattern_matches(pattern, fq_node_name):
    if not pattern.startswith('/'):
        pattern = '/' + pattern
    regex = re.escape(pattern).replace(r'/\*\*', '(/[^/]+)*').replace(r'\*\*', '.*')
    regex = regex.replace(r'\*', '[^/]*')
    return re.fullmatch(regex, fq_node_name) is not None or fnmatch.fnmatchcase(
        fq_node_name, pattern)


def parameter_overrides(arguments, node_name, fq_node_name):
    """Parameter values for one node: files first, then `-p` rules (later wins)."""
    out = {}
    for document in arguments.params_files:
        for pattern, body in document.items():
            if _node_pattern_matches(str(pattern), fq_node_name):
                _flatten('', body['ros__parameters'], out)
    for node, name, value in arguments.params:
        if node is None or node == node_name:
            out[name] = value
    return out
