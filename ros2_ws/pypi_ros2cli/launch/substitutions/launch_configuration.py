"""The value of a launch configuration (a declared argument or a SetLaunchConfiguration)."""
from ..substitution import Substitution, SubstitutionFailure
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class LaunchConfiguration(Substitution):

    def __init__(self, variable_name, *, default=None):
        self.__variable_name = normalize_to_list_of_substitutions(variable_name)
        self.__default = None if default is None else normalize_to_list_of_substitutions(default)

    @property
    def variable_name(self):
        return self.__variable_name

    def perform(self, context):
        name = perform_substitutions(context, self.__variable_name)
        if name in context.launch_configurations:
            return context.launch_configurations[name]
        if self.__default is not None:
            return perform_substitutions(context, self.__default)
        raise SubstitutionFailure(f"launch configuration '{name}' does not exist")

    def describe(self):
        return 'LaunchConfig({})'.format(' + '.join(s.describe() for s in self.__variable_name))
