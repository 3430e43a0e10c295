"""GroupAction: actions sharing a condition, with launch configurations scoped to the group."""
from ..action import Action
from .set_launch_configuration import (
    PopLaunchConfigurations, PushLaunchConfigurations, SetLaunchConfiguration)


class GroupAction(Action):

    def __init__(self, actions, *, scoped=True, forwarding=True, launch_configurations=None,
                 **kwargs):
        super().__init__(**kwargs)
        self.__actions = list(actions)
        self.__scoped = scoped
        self.__forwarding = forwarding
        self.__launch_configurations = dict(launch_configurations or {})

    def get_sub_entities(self):
        return list(self.__actions)

    def describe_sub_entities(self):
        return list(self.__actions)

    def execute(self, context):
        sets = [SetLaunchConfiguration(k, v) for k, v in self.__launch_configurations.items()]
        if not self.__scoped:
            return [*sets, *self.__actions]
        if not self.__forwarding:
            # A non-forwarding group starts from no configurations but those it sets.
            def clear(ctx):
                ctx.launch_configurations.clear()
            from .opaque_function import OpaqueFunction
            sets.insert(0, OpaqueFunction(function=lambda ctx: clear(ctx)))
        return [PushLaunchConfigurations(), *sets, *self.__actions, PopLaunchConfigurations()]
