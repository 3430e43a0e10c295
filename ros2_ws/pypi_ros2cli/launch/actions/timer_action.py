"""TimerAction: visit actions after a delay (cancelled if the launch shuts down first)."""
from ..action import Action
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class TimerAction(Action):

    def __init__(self, *, period, actions, cancel_on_shutdown=True, **kwargs):
        super().__init__(**kwargs)
        self.__period = period if isinstance(period, (int, float)) else \
            normalize_to_list_of_substitutions(period)
        self.__actions = list(actions)
        self.__cancel_on_shutdown = cancel_on_shutdown
        self.__timer = None

    def describe_sub_entities(self):
        return list(self.__actions)

    def execute(self, context):
        period = self.__period if isinstance(self.__period, (int, float)) else \
            float(perform_substitutions(context, self.__period))
        service = context.launch_service

        def fire():
            for action in self.__actions:
                service.visit(action)
        self.__timer = service.call_later(
            period, fire, cancel_on_shutdown=self.__cancel_on_shutdown)

    def cancel(self):
        if self.__timer is not None:
            self.__timer.cancel()
