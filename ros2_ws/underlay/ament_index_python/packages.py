"""Package lookups: prefix and share directory of an installed package."""
import os
import pathlib

from .resources import get_resource, get_resources
from .search_paths import get_search_paths


class PackageNotFoundError(KeyError):
    """Raised when no prefix in AMENT_PREFIX_PATH has the package (a KeyError, as in ROS 2)."""


def get_packages_with_prefixes():
    """Map every installed package name to its prefix."""
    return get_resources('packages')


def get_package_prefix(package_name):
    """Return the install prefix of a package, e.g. `/.../install/rlp_sim_pkg`."""
    try:
        return get_resource('packages', package_name)[1]
    except (LookupError, ValueError):
        raise PackageNotFoundError(
            "package '{}' not found, searching: {}".format(package_name, get_search_paths()))


def get_package_share_directory(package_name, print_warning=True):
    """Return `<prefix>/share/<package_name>` (warns, as ROS 2 does, when it is missing)."""
    path = os.path.join(get_package_prefix(package_name), 'share', package_name)
    if print_warning and not os.path.exists(path):
        import warnings
        warnings.warn(f"Share directory for {package_name} ({path}) does not exist.", stacklevel=2)
    return path


def get_package_share_path(package_name, print_warning=True):
    """Return the share directory as a pathlib.Path."""
    return pathlib.Path(get_package_share_directory(package_name, print_warning=print_warning))
