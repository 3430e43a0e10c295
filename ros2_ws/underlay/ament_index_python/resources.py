"""Resource lookups.

Each resource is a file `<prefix>/share/ament_index/resource_index/<type>/<name>`.
"""
import os

from .constants import RESOURCE_INDEX_SUBFOLDER
from .search_paths import get_search_paths


class InvalidResourceTypeNameError(ValueError):
    """A resource type name that is empty or contains a path separator."""


class InvalidResourceNameError(ValueError):
    """A resource name that is empty or contains a path separator."""


def _check_name(name, error):
    if not name or '/' in name or os.sep in name:
        raise error(name)


def get_resources(resource_type):
    """Map each resource name of a type to the first prefix that has it."""
    _check_name(resource_type, InvalidResourceTypeNameError)
    resources = {}
    for path in get_search_paths():
        resource_dir = os.path.join(path, RESOURCE_INDEX_SUBFOLDER, resource_type)
        if not os.path.isdir(resource_dir):
            continue
        for name in os.listdir(resource_dir):
            # Hidden files (editor backups and the like) are not resources.
            if name.startswith('.') or name in resources:
                continue
            if os.path.isfile(os.path.join(resource_dir, name)):
                resources[name] = path
    return resources


def get_resource(resource_type, resource_name):
    """Return (content, prefix) of a resource; raise LookupError when no prefix has it."""
    _check_name(resource_type, InvalidResourceTypeNameError)
    _check_name(resource_name, InvalidResourceNameError)
    for path in get_search_paths():
        resource = os.path.join(path, RESOURCE_INDEX_SUBFOLDER, resource_type, resource_name)
        if os.path.isfile(resource):
            with open(resource, encoding='utf-8') as f:
                return f.read(), path
    raise LookupError(
        "Could not find the resource '{}' of type '{}'".format(resource_name, resource_type))


def has_resource(resource_type, resource_name):
    """Return the prefix that has the resource, or None."""
    try:
        return get_resource(resource_type, resource_name)[1]
    except LookupError:
        return None


def get_resource_types():
    """Return the set of resource types found under any prefix."""
    types = set()
    for path in get_search_paths():
        index = os.path.join(path, RESOURCE_INDEX_SUBFOLDER)
        if os.path.isdir(index):
            types.update(
                t for t in os.listdir(index) if os.path.isdir(os.path.join(index, t)))
    return types
