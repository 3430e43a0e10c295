"""Shutdown: stop the whole launch (e.g. `on_exit=Shutdown()` on an essential process)."""
from ..action import Action


class Shutdown(Action):

    def __init__(self, *, reason='reason not given', **kwargs):
        super().__init__(**kwargs)
        self.__reason = reason

    def execute(self, context):
        context.launch_service.shutdown(reason=self.__reason)
