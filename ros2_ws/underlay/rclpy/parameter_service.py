"""The six parameter services every rclpy node offers (`/<node>/set_parameters`, ...).

They are what `ros2 param` and remote nodes use to read and change a node's parameters.
"""
from rcl_interfaces.msg import ListParametersResult, SetParametersResult
from rcl_interfaces.srv import (DescribeParameters, GetParameters, GetParameterTypes,
                                ListParameters, SetParameters, SetParametersAtomically)

from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import qos_profile_parameters


class ParameterService:

    def __init__(self, node):
        self._node = node
        prefix = node.get_fully_qualified_name()
        for srv_type, name, callback in (
                (DescribeParameters, 'describe_parameters', self._describe),
                (GetParameters, 'get_parameters', self._get),
                (GetParameterTypes, 'get_parameter_types', self._get_types),
                (ListParameters, 'list_parameters', self._list),
                (SetParameters, 'set_parameters', self._set),
                (SetParametersAtomically, 'set_parameters_atomically', self._set_atomically)):
            node.create_service(srv_type, f'{prefix}/{name}', callback,
                                qos_profile=qos_profile_parameters)

    def _describe(self, request, response):
        for name in request.names:
            try:
                response.descriptors.append(self._node.describe_parameter(name))
            except ParameterNotDeclaredException:
                response.descriptors = []
                break
        return response

    def _get(self, request, response):
        for name in request.names:
            if not self._node.has_parameter(name):
                response.values = []
                break
            response.values.append(self._node.get_parameter(name).get_parameter_value())
        return response

    def _get_types(self, request, response):
        types = []
        for name in request.names:
            p = self._node.get_parameter_or(name)
            types.append(p.type_.value)
        response.types = types
        return response

    def _list(self, request, response):
        names = sorted(self._node._parameters)
        depth = request.depth
        selected = []
        for name in names:
            if request.prefixes and not any(name == p or name.startswith(p + '.')
                                            for p in request.prefixes):
                continue
            if depth != ListParameters.Request.DEPTH_RECURSIVE and \
                    name.count('.') >= depth:
                continue
            selected.append(name)
        prefixes = sorted({n.rpartition('.')[0] for n in selected if '.' in n})
        response.result = ListParametersResult(names=selected, prefixes=prefixes)
        return response

    def _set(self, request, response):
        for msg in request.parameters:
            response.results.append(self._set_one([_from_msg(msg)]))
        return response

    def _set_atomically(self, request, response):
        response.result = self._set_one([_from_msg(m) for m in request.parameters])
        return response

    def _set_one(self, parameters):
        try:
            return self._node.set_parameters_atomically(parameters)
        except ParameterNotDeclaredException as e:
            return SetParametersResult(successful=False, reason=str(e))


def _from_msg(msg):
    return Parameter(msg.name, Parameter.Type(msg.value.type),
                     parameter_value_to_python(msg.value))
