"""SetEnvironmentVariable / UnsetEnvironmentVariable for the processes started after it."""
from ..action import Action
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class SetEnvironmentVariable(Action):

    def __init__(self, name, value, **kwargs):
        super().__init__(**kwargs)
        self.__name = normalize_to_list_of_substitutions(name)
        self.__value = normalize_to_list_of_substitutions(value)

    def execute(self, context):
        context.environment[perform_substitutions(context, self.__name)] = \
            perform_substitutions(context, self.__value)


class UnsetEnvironmentVariable(Action):

    def __init__(self, name, **kwargs):
        super().__init__(**kwargs)
        self.__name = normalize_to_list_of_substitutions(name)

    def execute(self, context):
        context.environment.pop(perform_substitutions(context, self.__name), None)
