"""rclpy.node.Node: a named participant in the ROS graph that owns publishers, timers, ..."""
import math

from rclpy import _arguments, _names
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.client import Client
from rclpy.clock import ROSClock
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterAlreadyDeclaredException, ParameterNotDeclaredException,
                              ParameterUninitializedException)
from rclpy.guard_condition import GuardCondition
from rclpy.logging import RcutilsLogger
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import _resolve_qos, qos_profile_services_default
from rclpy.service import Service
from rclpy.subscription import Subscription
from rclpy.timer import Rate, Timer
from rclpy.topic_endpoint_info import TopicEndpointInfo, TopicEndpointTypeEnum
from rclpy.utilities import get_default_context


class Node:

    PARAM_REL_TOL = 1e-6

    def __init__(self, node_name, *, context=None, cli_args=None, namespace=None,
                 use_global_arguments=True, enable_rosout=True, start_parameter_services=True,
                 parameter_overrides=None, allow_undeclared_parameters=False,
                 automatically_declare_parameters_from_overrides=False,
                 enable_logger_service=False):
        self._context = get_default_context() if context is None else context
        self._context._check()
        arguments = _arguments.RosArguments()
        if use_global_arguments:
            arguments.extend(self._context.arguments)
        if cli_args:
            tokens, _ = _arguments.split_ros_args(list(cli_args))
            arguments.extend(_arguments.parse_ros_args(tokens))
        self._arguments = arguments

        _names.validate_node_name(node_name)
        name, ns = node_name, _names.normalize_namespace(namespace or '')
        for rule_node, src, dst in arguments.remaps:
            if rule_node in (None, node_name) and src == '__node':
                name = dst
            elif rule_node in (None, node_name) and src == '__ns':
                ns = _names.normalize_namespace(dst)
        _names.validate_node_name(name)
        self._name, self._namespace = name, ns
        self._logger = RcutilsLogger(self.get_fully_qualified_name()[1:].replace('/', '.'))

        self.publishers, self.subscriptions, self.timers = [], [], []
        self.services, self.clients, self.guards, self.waitables = [], [], [], []
        self._default_callback_group = MutuallyExclusiveCallbackGroup()
        self._clock = ROSClock()

        self._parameters = {}
        self._descriptors = {}
        self._allow_undeclared = allow_undeclared_parameters
        self._pre_set_callbacks, self._on_set_callbacks, self._post_set_callbacks = [], [], []
        self._overrides = {
            k: Parameter(k, value=v) if not isinstance(v, Parameter) else v
            for k, v in _arguments.parameter_overrides(
                arguments, node_name, self.get_fully_qualified_name()).items()
            if v is not None}
        for p in parameter_overrides or []:
            self._overrides[p.name] = p
        if automatically_declare_parameters_from_overrides:
            for p in self._overrides.values():
                if p.name not in self._parameters:
                    self.declare_parameter(p.name, p.value)
        if 'use_sim_time' not in self._parameters:
            self.declare_parameter('use_sim_time', False)

        self._context._graph.add_node(id(self), self._namespace, self._name)
        if start_parameter_services:
            from rclpy.parameter_service import ParameterService
            with self._context._graph.batch():
                self._parameter_service = ParameterService(self)
        self._context._entities_changed()

    # -- identity -------------------------------------------------------------------------------

    @property
    def context(self):
        return self._context

    @property
    def default_callback_group(self):
        return self._default_callback_group

    @property
    def executor(self):
        return getattr(self, '_executor', None)

    @executor.setter
    def executor(self, new_executor):
        current = getattr(self, '_executor', None)
        if current is new_executor:
            return
        if current is not None:
            current.remove_node(self)
        if new_executor is not None:
            new_executor.add_node(self)

    def get_name(self):
        return self._name

    def get_namespace(self):
        return self._namespace

    def get_fully_qualified_name(self):
        return self._namespace.rstrip('/') + '/' + self._name

    def get_logger(self):
        return self._logger

    def get_clock(self):
        return self._clock

    # -- names ----------------------------------------------------------------------------------

    def resolve_topic_name(self, topic, *, only_expand=False):
        fq = _names.expand_name(topic, self._name, self._namespace)
        if only_expand:
            return fq
        return _names.remap_name(fq, self._arguments.remaps, self._name, self._namespace)

    def resolve_service_name(self, service, *, only_expand=False):
        fq = _names.expand_name(service, self._name, self._namespace, service=True)
        if only_expand:
            return fq
        return _names.remap_name(fq, self._arguments.remaps, self._name, self._namespace)

    def _dds_topic(self, dds_name, dds_type):
        from cyclonedds.topic import Topic

        from rlp_underlay import dds
        topics = self._context.__dict__.setdefault('_topics', {})
        key = (dds_name, dds_type.__idl_typename__)
        if key not in topics:
            dds.ensure_type_info(dds_type)
            topics[key] = Topic(self._context._participant, dds_name, dds_type)
        return topics[key]

    def _graph_associate(self, gid, is_writer):
        self._context._graph.associate(id(self), gid, is_writer)

    def _graph_dissociate(self, gid, is_writer):
        if self._context.ok():
            self._context._graph.dissociate(id(self), gid, is_writer)

    def _added(self, entity, group):
        (group or self._default_callback_group).add_entity(entity)
        self._context._entities_changed()
        return entity

    # -- entities -------------------------------------------------------------------------------

    def create_publisher(self, msg_type, topic, qos_profile, *, callback_group=None,
                         event_callbacks=None, qos_overriding_options=None,
                         publisher_class=Publisher):
        _check_msg_type(msg_type)
        qos = _resolve_qos(qos_profile)
        publisher = publisher_class(self, msg_type, self.resolve_topic_name(topic), qos,
                                    callback_group)
        self._graph_associate(publisher._gid, True)
        self.publishers.append(publisher)
        return self._added(publisher, callback_group)

    def create_subscription(self, msg_type, topic, callback, qos_profile, *,
                            callback_group=None, event_callbacks=None,
                            qos_overriding_options=None, raw=False):
        _check_msg_type(msg_type)
        qos = _resolve_qos(qos_profile)
        group = callback_group or self._default_callback_group
        subscription = Subscription(self, msg_type, self.resolve_topic_name(topic), callback,
                                    group, qos, raw)
        self._graph_associate(subscription._gid, False)
        self.subscriptions.append(subscription)
        return self._added(subscription, group)

    def create_timer(self, timer_period_sec, callback, callback_group=None, clock=None,
                     autostart=True):
        group = callback_group or self._default_callback_group
        period_ns = int(float(timer_period_sec) * 1e9)
        timer = Timer(callback, group, period_ns, clock or self._clock, context=self._context,
                      autostart=autostart)
        timer._node = self
        self.timers.append(timer)
        return self._added(timer, group)

    def create_rate(self, frequency, clock=None):
        if frequency <= 0:
            raise ValueError('frequency must be > 0')
        return Rate(frequency, self._context)

    def create_service(self, srv_type, srv_name, callback, *,
                       qos_profile=qos_profile_services_default, callback_group=None):
        _check_srv_type(srv_type)
        group = callback_group or self._default_callback_group
        service = Service(self, srv_type, self.resolve_service_name(srv_name), callback, group,
                          qos_profile)
        with self._context._graph.batch():
            for gid, is_writer in zip(service._gids, (False, True)):
                self._graph_associate(gid, is_writer)
        self.services.append(service)
        return self._added(service, group)

    def create_client(self, srv_type, srv_name, *, qos_profile=qos_profile_services_default,
                      callback_group=None):
        _check_srv_type(srv_type)
        group = callback_group or self._default_callback_group
        client = Client(self, srv_type, self.resolve_service_name(srv_name), qos_profile, group)
        with self._context._graph.batch():
            for gid, is_writer in zip(client._gids, (False, True)):
                self._graph_associate(gid, is_writer)
        self.clients.append(client)
        return self._added(client, group)

    def create_guard_condition(self, callback, callback_group=None):
        group = callback_group or self._default_callback_group
        guard = GuardCondition(callback, group, context=self._context)
        guard._node = self
        self.guards.append(guard)
        return self._added(guard, group)

    def _destroy_entity(self, entity, collection):
        if entity not in collection:
            return False
        collection.remove(entity)
        if hasattr(entity, '_destroy'):
            entity._destroy()
        self._context._entities_changed()
        return True

    def destroy_publisher(self, publisher):
        return self._destroy_entity(publisher, self.publishers)

    def destroy_subscription(self, subscription):
        return self._destroy_entity(subscription, self.subscriptions)

    def destroy_timer(self, timer):
        timer._canceled = True
        return self._destroy_entity(timer, self.timers)

    def destroy_service(self, service):
        return self._destroy_entity(service, self.services)

    def destroy_client(self, client):
        return self._destroy_entity(client, self.clients)

    def destroy_guard_condition(self, guard):
        return self._destroy_entity(guard, self.guards)

    def destroy_rate(self, rate):
        return True

    def destroy_node(self):
        with self._context._graph.batch():
            for collection in (self.publishers, self.subscriptions, self.timers,
                               self.services, self.clients, self.guards):
                for entity in list(collection):
                    self._destroy_entity(entity, collection)
        if self.executor is not None:
            self.executor.remove_node(self)
        if self._context.ok():
            self._context._graph.remove_node(id(self))
        return True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.destroy_node()

    # -- graph ----------------------------------------------------------------------------------

    def count_publishers(self, topic_name):
        fq = self.resolve_topic_name(topic_name)
        return len(self._context._graph.endpoints('writer', 'rt' + fq))

    def count_subscribers(self, topic_name):
        fq = self.resolve_topic_name(topic_name)
        return len(self._context._graph.endpoints('reader', 'rt' + fq))

    def count_clients(self, service_name):
        fq = self.resolve_service_name(service_name)
        return len(self._context._graph.endpoints('writer', 'rq' + fq + 'Request'))

    def count_services(self, service_name):
        fq = self.resolve_service_name(service_name)
        return len(self._context._graph.endpoints('reader', 'rq' + fq + 'Request'))

    def get_topic_names_and_types(self, no_demangle=False):
        found = {}
        for e in self._context._graph.endpoints():
            if no_demangle:
                found.setdefault(e.topic_name, set()).add(e.type_name)
                continue
            ros_type = _names.dds_type_to_ros(e.type_name)
            if e.topic_name.startswith('rt/') and ros_type:
                found.setdefault(e.topic_name[2:], set()).add(ros_type)
        return sorted((name, sorted(types)) for name, types in found.items())

    def get_service_names_and_types(self):
        return self._services_of(self._context._graph.endpoints())

    @staticmethod
    def _services_of(endpoints):
        found = {}
        for e in endpoints:
            for prefix, suffix, part in (('rq/', 'Request', '_Request'),
                                         ('rr/', 'Reply', '_Response')):
                ros_type = _names.dds_type_to_ros(e.type_name)
                if (e.topic_name.startswith(prefix) and e.topic_name.endswith(suffix)
                        and ros_type and ros_type.endswith(part)):
                    name = e.topic_name[2:-len(suffix)]
                    found.setdefault(name, set()).add(ros_type[:-len(part)])
        return sorted((name, sorted(types)) for name, types in found.items())

    def get_node_names(self):
        return [name for name, _ in self.get_node_names_and_namespaces()]

    def get_node_names_and_namespaces(self):
        return sorted({(name, ns) for ns, name, _, _ in self._context._graph.nodes()})

    def get_node_names_and_namespaces_with_enclaves(self):
        return [(name, ns, '/') for name, ns in self.get_node_names_and_namespaces()]

    def get_fully_qualified_node_names(self):
        return [ns.rstrip('/') + '/' + name for name, ns in self.get_node_names_and_namespaces()]

    def _endpoints_of_node(self, node_name, node_namespace):
        for ns, name, readers, writers in self._context._graph.nodes():
            if name == node_name and ns == node_namespace:
                return readers, writers
        from rclpy._rclpy_pybind11 import RCLError
        raise RCLError(f"Node name not found: {node_namespace.rstrip('/')}/{node_name}")

    def _topics_by_node(self, node_name, node_namespace, kind):
        readers, writers = self._endpoints_of_node(node_name, node_namespace)
        gids = writers if kind == 'writer' else readers
        return [e for e in self._context._graph.endpoints(kind) if e.gid in gids]

    def get_publisher_names_and_types_by_node(self, node_name, node_namespace,
                                              no_demangle=False):
        return self._topic_types(self._topics_by_node(node_name, node_namespace, 'writer'))

    def get_subscriber_names_and_types_by_node(self, node_name, node_namespace,
                                               no_demangle=False):
        return self._topic_types(self._topics_by_node(node_name, node_namespace, 'reader'))

    def get_service_names_and_types_by_node(self, node_name, node_namespace):
        return self._services_of([e for e in self._topics_by_node(node_name, node_namespace,
                                                                  'reader')
                                  if e.topic_name.startswith('rq/')])

    def get_client_names_and_types_by_node(self, node_name, node_namespace):
        return self._services_of([e for e in self._topics_by_node(node_name, node_namespace,
                                                                  'writer')
                                  if e.topic_name.startswith('rq/')])

    @staticmethod
    def _topic_types(endpoints):
        found = {}
        for e in endpoints:
            ros_type = _names.dds_type_to_ros(e.type_name)
            if e.topic_name.startswith('rt/') and ros_type:
                found.setdefault(e.topic_name[2:], set()).add(ros_type)
        return sorted((name, sorted(types)) for name, types in found.items())

    def get_publishers_info_by_topic(self, topic_name, no_mangle=False):
        return self._endpoint_info(topic_name, 'writer', no_mangle)

    def get_subscriptions_info_by_topic(self, topic_name, no_mangle=False):
        return self._endpoint_info(topic_name, 'reader', no_mangle)

    def _endpoint_info(self, topic_name, kind, no_mangle):
        from rlp_underlay import dds
        fq = topic_name if no_mangle else 'rt' + self.resolve_topic_name(topic_name)
        graph = self._context._graph
        out = []
        for e in graph.endpoints(kind, fq):
            owner = graph.node_of(e.gid) or ('_NODE_NAMESPACE_UNKNOWN_', '_NODE_NAME_UNKNOWN_')
            user_data = {}
            try:
                from cyclonedds.qos import Policy
                user_data = dds.parse_user_data(e.qos[Policy.Userdata].data)
            except Exception:
                pass
            out.append(TopicEndpointInfo(
                node_name=owner[1], node_namespace=owner[0],
                topic_type=_names.dds_type_to_ros(e.type_name) or e.type_name,
                topic_type_hash=user_data.get('typehash', 'INVALID'),
                endpoint_type=(TopicEndpointTypeEnum.PUBLISHER if kind == 'writer'
                               else TopicEndpointTypeEnum.SUBSCRIPTION),
                endpoint_gid=list(e.gid), qos_profile=_qos_from_dds(e.qos)))
        return out

    # -- parameters -----------------------------------------------------------------------------

    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        return self.declare_parameters('', [(name, value, descriptor)], ignore_override)[0]

    def declare_parameters(self, namespace, parameters, ignore_override=False):
        from rcl_interfaces.msg import ParameterDescriptor
        declared = []
        for entry in parameters:
            if isinstance(entry, str) or not isinstance(entry, (tuple, list)):
                raise TypeError('parameters must be tuples of (name[, value[, descriptor]])')
            name = entry[0]
            value = entry[1] if len(entry) > 1 else None
            descriptor = (entry[2] if len(entry) > 2 and entry[2] is not None
                          else ParameterDescriptor())
            full_name = f'{namespace}.{name}' if namespace else name
            if not isinstance(full_name, str) or not full_name:
                raise TypeError('parameter name must be a non-empty string')
            if full_name in self._parameters:
                raise ParameterAlreadyDeclaredException([full_name])
            descriptor.name = full_name
            if isinstance(value, Parameter.Type):
                declared_type, value = value, None
            elif value is None:
                declared_type = Parameter.Type.NOT_SET
                descriptor.dynamic_typing = True
            else:
                declared_type = Parameter.Type.from_parameter_value(value)
            descriptor.type = declared_type.value
            if not ignore_override and full_name in self._overrides:
                override = self._overrides[full_name]
                if (declared_type != Parameter.Type.NOT_SET and not descriptor.dynamic_typing
                        and override.type_ != declared_type):
                    raise InvalidParameterTypeException(override, declared_type.name)
                value = override.value
            parameter = Parameter(full_name, value=value)
            if value is not None:
                result = self._run_set_callbacks([parameter], {full_name: descriptor})
                if not result.successful:
                    raise InvalidParameterValueException(full_name, value, result.reason)
            self._descriptors[full_name] = descriptor
            self._parameters[full_name] = parameter
            self._post_set([parameter])
            declared.append(parameter)
        return declared

    def undeclare_parameter(self, name):
        if name not in self._parameters:
            raise ParameterNotDeclaredException(name)
        if self._descriptors[name].read_only:
            from rclpy.exceptions import ParameterImmutableException
            raise ParameterImmutableException(name)
        del self._parameters[name]
        del self._descriptors[name]

    def has_parameter(self, name):
        return name in self._parameters

    def get_parameter(self, name):
        if name in self._parameters:
            parameter = self._parameters[name]
            if (parameter.type_ == Parameter.Type.NOT_SET
                    and Parameter.Type(self._descriptors[name].type) != Parameter.Type.NOT_SET):
                raise ParameterUninitializedException(name)
            return parameter
        if self._allow_undeclared:
            return Parameter(name, Parameter.Type.NOT_SET, None)
        raise ParameterNotDeclaredException(name)

    def get_parameter_or(self, name, alternative_value=None):
        if alternative_value is None:
            alternative_value = Parameter(name, Parameter.Type.NOT_SET)
        return self._parameters.get(name, alternative_value)

    def get_parameters(self, names):
        return [self.get_parameter(n) for n in names]

    def get_parameters_by_prefix(self, prefix):
        dotted = prefix + '.' if prefix else ''
        return {name[len(dotted):]: p for name, p in self._parameters.items()
                if name.startswith(dotted)}

    def describe_parameter(self, name):
        if name not in self._descriptors:
            raise ParameterNotDeclaredException(name)
        return self._descriptors[name]

    def describe_parameters(self, names):
        return [self.describe_parameter(n) for n in names]

    def set_parameters(self, parameter_list):
        return [self.set_parameters_atomically([p]) for p in parameter_list]

    def set_parameters_atomically(self, parameter_list):
        from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
        for callback in self._pre_set_callbacks:
            parameter_list = callback(parameter_list)
            if not parameter_list:
                return SetParametersResult(successful=False,
                                           reason='parameter list cannot be empty, this might '
                                                  'be caused by pre_set_parameter_callback')
        descriptors = {}
        for p in parameter_list:
            if p.name not in self._parameters:
                if not self._allow_undeclared:
                    raise ParameterNotDeclaredException(p.name)
                descriptors[p.name] = ParameterDescriptor(name=p.name, dynamic_typing=True)
                continue
            descriptor = self._descriptors[p.name]
            descriptors[p.name] = descriptor
            if descriptor.read_only:
                return SetParametersResult(successful=False,
                                           reason=f'Trying to set a read-only parameter: '
                                                  f'{p.name}.')
            declared = Parameter.Type(descriptor.type)
            if (not descriptor.dynamic_typing and declared != Parameter.Type.NOT_SET
                    and p.type_ != declared):
                return SetParametersResult(
                    successful=False,
                    reason=f'Wrong parameter type, parameter {{{p.name}}} is of type '
                           f'{{{declared.name}}}, setting it to {{{p.type_.name}}} is not '
                           'allowed.')
        result = self._run_set_callbacks(parameter_list, descriptors)
        if not result.successful:
            return result
        for p in parameter_list:
            if p.name not in self._parameters:
                self._descriptors[p.name] = descriptors[p.name]
            self._parameters[p.name] = p
        self._post_set(parameter_list)
        return result

    def _run_set_callbacks(self, parameter_list, descriptors):
        from rcl_interfaces.msg import SetParametersResult
        for p in parameter_list:
            reason = _range_violation(p, descriptors.get(p.name))
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        for callback in self._on_set_callbacks:
            result = callback(parameter_list)
            if not result.successful:
                return result
        return SetParametersResult(successful=True)

    def _post_set(self, parameter_list):
        for callback in self._post_set_callbacks:
            callback(parameter_list)

    def add_on_set_parameters_callback(self, callback):
        self._on_set_callbacks.insert(0, callback)
        return callback

    def remove_on_set_parameters_callback(self, callback):
        self._on_set_callbacks.remove(callback)

    def add_pre_set_parameters_callback(self, callback):
        self._pre_set_callbacks.insert(0, callback)
        return callback

    def remove_pre_set_parameters_callback(self, callback):
        self._pre_set_callbacks.remove(callback)

    def add_post_set_parameters_callback(self, callback):
        self._post_set_callbacks.insert(0, callback)
        return callback

    def remove_post_set_parameters_callback(self, callback):
        self._post_set_callbacks.remove(callback)

    @property
    def _parameter_overrides(self):
        return dict(self._overrides)


def _check_msg_type(msg_type):
    if not hasattr(msg_type, '_dds_type') or not hasattr(msg_type, '_TYPE_HASH'):
        raise TypeError(f'{msg_type!r} is not a ROS message type')


def _check_srv_type(srv_type):
    if not hasattr(srv_type, 'Request') or not hasattr(srv_type, '_dds_request_type'):
        raise TypeError(f'{srv_type!r} is not a ROS service type')


def _range_violation(parameter, descriptor):
    if descriptor is None or parameter.value is None:
        return None
    value = parameter.value
    for ranges, kind in ((descriptor.floating_point_range, float),
                         (descriptor.integer_range, int)):
        if not ranges or not isinstance(value, (int, float)) or isinstance(value, bool):
            continue
        r = ranges[0]
        low, high = r.from_value, r.to_value
        tol = Node.PARAM_REL_TOL * max(abs(low), abs(high), 1.0)
        if value < low - tol or value > high + tol:
            return f'Parameter {parameter.name} out of range. Min: {low}, Max: {high}'
        if r.step and not math.isclose(((value - low) / r.step) % 1, 0, abs_tol=1e-6) and \
                not math.isclose(value, high, rel_tol=Node.PARAM_REL_TOL):
            return f'The parameter value for {parameter.name} is not a valid step'
    return None


def _qos_from_dds(dds_qos):
    """The ROS QoS of a discovered endpoint, from its DDS QoS."""
    from cyclonedds.qos import Policy
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    profile = QoSProfile(depth=1)
    policies = {p.__scope__: p for p in dds_qos}
    reliability = policies.get('Reliability')
    if reliability is not None:
        profile.reliability = (ReliabilityPolicy.BEST_EFFORT
                               if reliability == Policy.Reliability.BestEffort
                               else ReliabilityPolicy.RELIABLE)
    durability = policies.get('Durability')
    if durability is not None:
        profile.durability = (DurabilityPolicy.TRANSIENT_LOCAL
                              if durability == Policy.Durability.TransientLocal
                              else DurabilityPolicy.VOLATILE)
    history = policies.get('History')
    if history == Policy.History.KeepAll:
        profile.history = HistoryPolicy.KEEP_ALL
    elif history is not None:
        profile.depth = history.depth
    return profile
