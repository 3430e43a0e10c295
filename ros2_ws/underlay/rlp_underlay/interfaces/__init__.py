"""ROS interface types of the underlay, generated from the .msg/.srv texts at import time.

The definitions live where a ROS install keeps them, beside each package: `std_msgs/msg/
String.msg`, `std_srvs/srv/Trigger.srv`. Each package's msg/srv module calls export(), which
builds its classes once (and their nested types first) and puts them in the module, so that
`from std_msgs.msg import String` works as on ROS 2.
"""
import sys
import types
from functools import lru_cache
from pathlib import Path

from . import type_hash
from .generator import make_message_class, make_service_class, module_name
from .parser import parse_message, parse_service

ROOT = Path(__file__).resolve().parents[2]   # ros2_ws/underlay: one folder per ROS package


def definition_path(pkg: str, kind: str, name: str) -> Path:
    return ROOT / pkg / kind / f'{name}.{kind}'


@lru_cache(maxsize=None)
def _service_specs(pkg: str, name: str):
    return parse_service(pkg, name, definition_path(pkg, 'srv', name).read_text())


@lru_cache(maxsize=None)
def message_spec(type_name: str):
    """The parsed spec of 'pkg/msg/Name' or of a service part 'pkg/srv/Name_Request'."""
    if type_name == type_hash.SERVICE_EVENT_INFO.type_name:
        return type_hash.SERVICE_EVENT_INFO
    pkg, kind, name = type_name.split('/')
    if kind == 'srv':
        service, _, part = name.rpartition('_')
        request, response = _service_specs(pkg, service)
        return {'Request': request, 'Response': response}[part]
    return parse_message(pkg, name, definition_path(pkg, kind, name).read_text())


def _individual(type_name: str) -> dict:
    spec = message_spec(type_name)
    return type_hash.individual_description(spec.type_name, spec.fields)


@lru_cache(maxsize=None)
def get_message_class(type_name: str):
    """The class of 'pkg/msg/Name' (or 'pkg/srv/Name_Request'), built on first use."""
    spec = message_spec(type_name)
    return make_message_class(spec, type_hash.message_hash(spec, _individual), get_message_class)


@lru_cache(maxsize=None)
def get_service_class(type_name: str):
    pkg, _, name = type_name.split('/')
    request, response = _service_specs(pkg, name)
    service, event = type_hash.service_descriptions(pkg, name, request, response)
    lookup = (lambda n: event if n == event['type_name'] else _individual(n))
    return make_service_class(pkg, name, get_message_class(request.type_name),
                              get_message_class(response.type_name),
                              type_hash.rihs01(type_hash.full_description(service, lookup)))


def interface_names(pkg: str, kind: str):
    return sorted(p.stem for p in (ROOT / pkg / kind).glob(f'*.{kind}'))


def export(module_globals: dict):
    """Fill a `pkg.msg` / `pkg.srv` module with its classes, as rosidl's __init__ does.

    Also registers rosidl's per-type modules (std_msgs.msg._string), which rclpy code and
    pickle refer to through each class's __module__.
    """
    pkg, kind = module_globals['__name__'].split('.')
    names = interface_names(pkg, kind)
    for name in names:
        cls = (get_message_class if kind == 'msg' else get_service_class)(f'{pkg}/{kind}/{name}')
        module_globals[name] = cls
        sub = types.ModuleType(module_name(pkg, kind, name))
        setattr(sub, name, cls)
        if kind == 'srv':
            for part in (cls.Request, cls.Response):
                setattr(sub, part.__name__, part)
        sys.modules.setdefault(sub.__name__, sub)
    module_globals['__all__'] = names
