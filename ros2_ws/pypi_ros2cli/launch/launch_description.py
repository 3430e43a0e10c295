"""A LaunchDescription: the list of entities a launch file returns."""
from .launch_description_entity import LaunchDescriptionEntity


class LaunchDescription(LaunchDescriptionEntity):

    def __init__(self, initial_entities=None, *, deprecated_reason=None):
        self.__entities = list(initial_entities or [])
        self.deprecated_reason = deprecated_reason

    @property
    def entities(self):
        return self.__entities

    def add_entity(self, entity):
        self.__entities.append(entity)

    def add_action(self, action):
        self.add_entity(action)

    def visit(self, context):
        return list(self.__entities)

    def describe_sub_entities(self):
        return list(self.__entities)

    def get_launch_arguments(self):
        """All DeclareLaunchArgument actions reachable without running anything, in order."""
        from .actions.declare_launch_argument import DeclareLaunchArgument
        found, seen = [], set()

        def walk(entity):
            if isinstance(entity, DeclareLaunchArgument):
                if entity.name not in seen:
                    seen.add(entity.name)
                    found.append(entity)
                return
            for sub in entity.describe_sub_entities():
                walk(sub)

        walk(self)
        return found
