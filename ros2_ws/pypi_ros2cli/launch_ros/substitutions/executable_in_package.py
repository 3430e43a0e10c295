"""The path of `<prefix>/lib/<package>/<executable>`, where ros2 run and launch find nodes."""
import os

from ament_index_python.packages import PackageNotFoundError, get_package_prefix
from launch.substitution import Substitution, SubstitutionFailure
from launch.utilities import normalize_to_list_of_substitutions, perform_substitutions


def find_executable(package, executable):
    """Return the executable's path; raise SubstitutionFailure with ROS 2's wording otherwise."""
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise SubstitutionFailure(f"package '{package}' not found")
    libexec = os.path.join(prefix, 'lib', package)
    if not os.path.isdir(libexec):
        raise SubstitutionFailure(
            "package '{}' found at '{}', but libexec directory '{}' does not exist".format(
                package, prefix, libexec))
    path = os.path.join(libexec, executable)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise SubstitutionFailure(
            f"executable '{executable}' not found on the libexec directory '{libexec}'")
    return path


class ExecutableInPackage(Substitution):

    def __init__(self, executable, package):
        self.__executable = normalize_to_list_of_substitutions(executable)
        self.__package = normalize_to_list_of_substitutions(package)

    def perform(self, context):
        return find_executable(perform_substitutions(context, self.__package),
                               perform_substitutions(context, self.__executable))
