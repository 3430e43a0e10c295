"""Find message and service classes by name ('std_msgs/msg/String', or 'std_msgs/String')."""
import importlib


def is_message(interface) -> bool:
    return hasattr(interface, '_dds_type') and hasattr(interface, 'get_fields_and_field_types')


def is_service(interface) -> bool:
    return hasattr(interface, 'Request') and hasattr(interface, 'Response')


def get_interface(identifier: str):
    """The class named 'pkg/msg/Name' or 'pkg/srv/Name'.

    :raises ValueError: for a malformed name; ModuleNotFoundError or AttributeError for an
        unknown package or type, as in ROS 2.
    """
    parts = identifier.split('/')
    if len(parts) != 3 or not all(parts) or parts[1] not in ('msg', 'srv', 'action'):
        raise ValueError(
            f"Invalid name '{identifier}'. Expected three parts separated by '/', "
            "e.g. 'std_msgs/msg/String'")
    pkg, kind, name = parts
    module = importlib.import_module(f'{pkg}.{kind}')
    return getattr(module, name)


def _full_name(identifier: str, kind: str) -> str:
    parts = identifier.split('/')
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    return '/'.join(parts)


def get_message(identifier: str):
    interface = get_interface(_full_name(identifier, 'msg'))
    if not is_message(interface):
        raise ValueError(f"Expected the full name of a message, got '{identifier}'")
    return interface


def get_service(identifier: str):
    interface = get_interface(_full_name(identifier, 'srv'))
    if not is_service(interface):
        raise ValueError(f"Expected the full name of a service, got '{identifier}'")
    return interface
