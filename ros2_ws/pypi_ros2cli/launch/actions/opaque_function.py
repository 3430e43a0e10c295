"""OpaqueFunction: call a Python function with the context; it may return more actions."""
from ..action import Action


class OpaqueFunction(Action):

    def __init__(self, *, function, args=None, kwargs=None, **action_kwargs):
        super().__init__(**action_kwargs)
        if not callable(function):
            raise TypeError("OpaqueFunction expected a callable for 'function'")
        self.__function = function
        self.__args = list(args or [])
        self.__kwargs = dict(kwargs or {})

    def execute(self, context):
        return self.__function(context, *self.__args, **self.__kwargs)
