"""Set, push and pop launch configurations."""
from ..action import Action
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class SetLaunchConfiguration(Action):

    def __init__(self, name, value, **kwargs):
        super().__init__(**kwargs)
        self.__name = normalize_to_list_of_substitutions(name)
        self.__value = normalize_to_list_of_substitutions(value)

    def execute(self, context):
        context.launch_configurations[perform_substitutions(context, self.__name)] = \
            perform_substitutions(context, self.__value)


class PushLaunchConfigurations(Action):

    def execute(self, context):
        context._push_launch_configurations()


class PopLaunchConfigurations(Action):

    def execute(self, context):
        context._pop_launch_configurations()
