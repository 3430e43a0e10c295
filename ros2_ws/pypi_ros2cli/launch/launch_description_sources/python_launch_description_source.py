"""Load a Python launch file: a module with `generate_launch_description()`."""
import importlib.util
import os

from ..launch_description import LaunchDescription
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class InvalidPythonLaunchFileError(Exception):
    """The file could not be loaded or lacks generate_launch_description()."""


def get_launch_description_from_python_launch_file(python_launch_file_path):
    path = os.path.abspath(python_launch_file_path)
    if not os.path.isfile(path):
        raise InvalidPythonLaunchFileError(f"launch file at '{path}' does not exist")
    module_name = os.path.basename(path).replace('.', '_')
    spec = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if not hasattr(module, 'generate_launch_description'):
        raise InvalidPythonLaunchFileError(
            "launch file at '{}' does not contain the required function "
            "'generate_launch_description()'".format(path))
    description = module.generate_launch_description()
    if not isinstance(description, LaunchDescription):
        raise InvalidPythonLaunchFileError(
            f"generate_launch_description() of '{path}' did not return a LaunchDescription")
    return description


class PythonLaunchDescriptionSource:

    def __init__(self, launch_file_path):
        self.__path = normalize_to_list_of_substitutions(launch_file_path)
        self.__location = None
        self.__description = None

    @property
    def location(self):
        return self.__location

    def try_get_launch_description_without_context(self):
        """The description when the path is plain text (used by `ros2 launch -s`)."""
        from ..substitutions import TextSubstitution
        if all(isinstance(s, TextSubstitution) for s in self.__path):
            return self.get_launch_description(None)
        return None

    def get_launch_description(self, context):
        if self.__description is None:
            path = ''.join(s.perform(context) for s in self.__path) if context is None \
                else perform_substitutions(context, self.__path)
            self.__location = os.path.abspath(path)
            self.__description = get_launch_description_from_python_launch_file(path)
        return self.__description


# ROS 2 picks the loader by file extension; here only Python launch files exist.
AnyLaunchDescriptionSource = PythonLaunchDescriptionSource
