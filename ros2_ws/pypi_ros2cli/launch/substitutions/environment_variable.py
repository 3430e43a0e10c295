"""The value of an environment variable of the launch."""
from ..substitution import Substitution, SubstitutionFailure
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class EnvironmentVariable(Substitution):

    def __init__(self, name, *, default_value=None):
        self.__name = normalize_to_list_of_substitutions(name)
        self.__default = (None if default_value is None
                          else normalize_to_list_of_substitutions(default_value))

    def perform(self, context):
        name = perform_substitutions(context, self.__name)
        value = context.environment.get(name)
        if value is not None:
            return value
        if self.__default is None:
            raise SubstitutionFailure(f"environment variable '{name}' does not exist")
        return perform_substitutions(context, self.__default)
