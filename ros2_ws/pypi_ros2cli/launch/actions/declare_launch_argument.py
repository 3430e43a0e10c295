"""DeclareLaunchArgument: a named argument of a launch file (`name:=value` on the command line)."""
from ..action import Action
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class DeclareLaunchArgument(Action):

    def __init__(self, name, *, default_value=None, description=None, choices=None, **kwargs):
        super().__init__(**kwargs)
        self.__name = name
        self.__default_value = (None if default_value is None
                                else normalize_to_list_of_substitutions(default_value))
        self.__choices = None if choices is None else [str(c) for c in choices]
        if description is None:
            description = 'no description given'
            if self.__choices:
                description = 'One of: ' + str(self.__choices)
        elif self.__choices:
            description += '. Valid choices are: ' + str(self.__choices)
        self.__description = description

    @property
    def name(self):
        return self.__name

    @property
    def default_value(self):
        return self.__default_value

    @property
    def description(self):
        return self.__description

    @property
    def choices(self):
        return self.__choices

    def execute(self, context):
        if self.__name not in context.launch_configurations:
            if self.__default_value is None:
                raise RuntimeError(
                    'Required launch argument "{}" (description: "{}") was not provided'.format(
                        self.__name, self.__description))
            context.launch_configurations[self.__name] = perform_substitutions(
                context, self.__default_value)
        value = context.launch_configurations[self.__name]
        if self.__choices is not None and value not in self.__choices:
            raise RuntimeError(
                'Argument "{}" provided value "{}" is not valid. Valid options are: {}'.format(
                    self.__name, value, self.__choices))
        return None
