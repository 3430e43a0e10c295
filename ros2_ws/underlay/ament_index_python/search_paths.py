"""The install prefixes to search, in AMENT_PREFIX_PATH order (first wins, as in ROS 2)."""
import os

from .constants import AMENT_PREFIX_PATH_ENV_VAR


def get_search_paths():
    """The existing prefixes of AMENT_PREFIX_PATH; EnvironmentError when it is unset."""
    ament_prefix_path = os.environ.get(AMENT_PREFIX_PATH_ENV_VAR)
    if not ament_prefix_path:
        raise EnvironmentError(
            "Environment variable '{}' is not set or empty".format(AMENT_PREFIX_PATH_ENV_VAR))
    paths = ament_prefix_path.split(os.pathsep)
    return [p for p in paths if p and os.path.exists(p)]
