"""launch_ros.actions.Node: run a package's executable as a ROS node process.

The command line is the one ROS 2 builds:
    <prefix>/lib/<pkg>/<exe> [arguments] --ros-args [ros_arguments] -r __node:=NAME -r __ns:=NS
        --params-file FILE ... -r from:=to ...
Parameter dicts are written to a temporary YAML file under the `/**` wildcard, as ROS 2 does.
"""
import os
import pathlib
import tempfile

import yaml

from launch.actions import ExecuteProcess
from launch.substitution import Substitution
from launch.utilities import (
    is_substitution_like, normalize_to_list_of_substitutions, perform_substitutions, perform_typed)

from ..parameter_descriptions import ParameterFile, ParameterValue
from ..substitutions import ExecutableInPackage
from .push_ros_namespace import NAMESPACE_KEY, join_namespace


def _text(context, value):
    return perform_substitutions(context, normalize_to_list_of_substitutions(value))


def _evaluate_value(context, value):
    if isinstance(value, ParameterValue):
        return value.evaluate(context)
    if is_substitution_like(value):
        return perform_typed(context, normalize_to_list_of_substitutions(value))
    if isinstance(value, (list, tuple)):
        return [_evaluate_value(context, v) for v in value]
    return value


def _flatten(context, params, prefix=''):
    """{'a': {'b': 1}} -> {'a.b': 1}, with names and values evaluated."""
    flat = {}
    for key, value in params.items():
        name = prefix + (key if isinstance(key, str) else _text(context, key))
        if isinstance(value, dict):
            flat.update(_flatten(context, value, name + '.'))
        else:
            flat[name] = _evaluate_value(context, value)
    return flat


class Node(ExecuteProcess):

    def __init__(self, *, executable, package=None, name=None, namespace=None,
                 exec_name=None, parameters=None, remappings=None, ros_arguments=None,
                 arguments=None, **kwargs):
        program = ExecutableInPackage(package=package, executable=executable) \
            if package is not None else executable
        cmd = [program] + list(arguments or [])
        super().__init__(cmd=cmd, name=exec_name, **kwargs)
        self.__package = package
        self.__executable = executable
        self.__node_name = name
        self.__namespace = namespace
        self.__parameters = list(parameters or [])
        self.__remappings = list(remappings or [])
        self.__ros_arguments = list(ros_arguments or [])
        self.__final_node_name = None

    @property
    def node_package(self):
        return self.__package

    @property
    def node_executable(self):
        return self.__executable

    @property
    def node_name(self):
        """The node's full name once the action ran (e.g. '/ns/talker')."""
        return self.__final_node_name

    def _default_name(self, cmd):
        return os.path.basename(cmd[0])

    def _perform_cmd(self, context):
        cmd = super()._perform_cmd(context)
        ros_args = [_text(context, a) for a in self.__ros_arguments]
        name = None if self.__node_name is None else _text(context, self.__node_name)
        if name is not None:
            ros_args += ['-r', f'__node:={name}']
        base_ns = context.launch_configurations.get(NAMESPACE_KEY, '')
        namespace = None
        if self.__namespace is not None:
            namespace = join_namespace(base_ns, _text(context, self.__namespace))
        elif base_ns:
            namespace = base_ns
        if namespace is not None:
            ros_args += ['-r', f'__ns:={namespace}']
        for entry in self.__parameters:
            ros_args += ['--params-file', self._parameter_file(context, entry)]
        for source, target in self.__remappings:
            ros_args += ['-r', f'{_text(context, source)}:={_text(context, target)}']
        if name is not None:
            ns = namespace or '/'
            self.__final_node_name = ns.rstrip('/') + '/' + name
        return cmd + (['--ros-args', *ros_args] if ros_args else [])

    def _parameter_file(self, context, entry):
        """A parameters file path for one entry of `parameters`."""
        if isinstance(entry, dict):
            content = {'/**': {'ros__parameters': _flatten(context, entry)}}
            fd, path = tempfile.mkstemp(prefix='launch_params_', suffix='.yaml')
            with open(fd, 'w', encoding='utf-8') as f:
                yaml.safe_dump(content, f, default_flow_style=False)
            context.launch_service.add_temp_file(path)
            return path
        if isinstance(entry, ParameterFile):
            return entry.evaluate(context)
        if isinstance(entry, (str, pathlib.PurePath, Substitution, list, tuple)):
            return _text(context, entry)
        raise TypeError(
            f"parameters entries must be dicts or file paths, got '{type(entry).__name__}'")
