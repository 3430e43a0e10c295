"""Package lookups through the ament index (also exported by launch_ros.substitutions)."""
from ament_index_python.packages import get_package_prefix, get_package_share_directory

from ..substitution import Substitution
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class FindPackagePrefix(Substitution):

    def __init__(self, package):
        self.__package = normalize_to_list_of_substitutions(package)

    @property
    def package(self):
        return self.__package

    def perform(self, context):
        return get_package_prefix(perform_substitutions(context, self.__package))


class FindPackageShare(FindPackagePrefix):

    def perform(self, context):
        return get_package_share_directory(perform_substitutions(context, self.package))

    def find(self, package_name):
        return get_package_share_directory(package_name)
