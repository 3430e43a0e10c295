"""The base class of actions: executed when visited, unless their condition is false."""
from .launch_description_entity import LaunchDescriptionEntity


class Action(LaunchDescriptionEntity):

    def __init__(self, *, condition=None):
        self.__condition = condition

    @property
    def condition(self):
        return self.__condition

    def visit(self, context):
        if self.__condition is not None and not self.__condition.evaluate(context):
            return None
        return self.execute(context)

    def execute(self, context):
        """Do the action's work; return entities to visit next, or None."""
        return None

    def describe(self):
        return f'{type(self).__name__}'
