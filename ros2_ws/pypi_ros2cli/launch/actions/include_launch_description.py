"""IncludeLaunchDescription: load another launch file, passing it launch arguments."""
from ..action import Action
from ..launch_description import LaunchDescription
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions
from .set_launch_configuration import SetLaunchConfiguration


class IncludeLaunchDescription(Action):

    def __init__(self, launch_description_source, *, launch_arguments=None, **kwargs):
        super().__init__(**kwargs)
        self.__source = launch_description_source
        self.__launch_arguments = [
            (normalize_to_list_of_substitutions(k), normalize_to_list_of_substitutions(v))
            for k, v in (dict(launch_arguments).items()
                         if isinstance(launch_arguments, dict) else (launch_arguments or []))]

    @property
    def launch_description_source(self):
        return self.__source

    @property
    def launch_arguments(self):
        return self.__launch_arguments

    def describe_sub_entities(self):
        # Only an already-built description can be inspected without running the launch.
        return [self.__source] if isinstance(self.__source, LaunchDescription) else []

    def execute(self, context):
        if isinstance(self.__source, LaunchDescription):
            launch_description, location = self.__source, None
        else:
            launch_description = self.__source.get_launch_description(context)
            location = self.__source.location
        given = {perform_substitutions(context, k): perform_substitutions(context, v)
                 for k, v in self.__launch_arguments}
        # Fail early, naming every missing argument, as ROS 2 does.
        for argument in launch_description.get_launch_arguments():
            if (argument.default_value is None and argument.name not in given
                    and argument.name not in context.launch_configurations):
                raise RuntimeError(
                    "Included launch description missing required argument '{}' "
                    "(description: '{}'), given: [{}]".format(
                        argument.name, argument.description, ', '.join(given)))
        entities = [SetLaunchConfiguration(k, v) for k, v in given.items()]
        if location is not None:
            from .opaque_function import OpaqueFunction

            def set_location(ctx, path=location):
                import os
                ctx.extend_locals({'current_launch_file_path': path,
                                   'current_launch_file_directory': os.path.dirname(path)})
            entities.insert(0, OpaqueFunction(function=set_location))
        return [*entities, launch_description]
