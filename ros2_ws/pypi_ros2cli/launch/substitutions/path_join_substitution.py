"""os.path.join of substitutions, e.g. [FindPackageShare('p'), 'launch', 'x.launch.py']."""
import os

from ..substitution import Substitution
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class PathJoinSubstitution(Substitution):

    def __init__(self, substitutions):
        # Each element is one path component, itself possibly a list of substitutions.
        self.__parts = [normalize_to_list_of_substitutions(s) for s in substitutions]

    def perform(self, context):
        return os.path.join(*[perform_substitutions(context, p) for p in self.__parts])

    def __truediv__(self, other):
        return PathJoinSubstitution([*self.__parts, other])
