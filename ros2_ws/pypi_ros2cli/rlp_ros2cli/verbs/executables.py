"""Where ros2 finds a package's executables: every executable file under `<prefix>/lib/<pkg>`."""
import os

from ament_index_python.packages import get_package_prefix


def get_executable_paths(package_name):
    """All executables of a package (raises PackageNotFoundError for an unknown package)."""
    base = os.path.join(get_package_prefix(package_name), 'lib', package_name)
    paths = []
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames[:] = [d for d in dirnames if not d.startswith('.')]  # skip .git and the like
        for name in filenames:
            path = os.path.join(dirpath, name)
            if os.access(path, os.X_OK) and os.path.isfile(path):
                paths.append(path)
    return sorted(paths)


class MultipleExecutables(Exception):

    def __init__(self, paths):
        super().__init__(paths)
        self.paths = paths


def get_executable_path(*, package_name, executable_name):
    """The one executable of that name, None if there is none."""
    matches = [p for p in get_executable_paths(package_name)
               if os.path.basename(p) == executable_name]
    if len(matches) > 1:
        raise MultipleExecutables(matches)
    return matches[0] if matches else None
