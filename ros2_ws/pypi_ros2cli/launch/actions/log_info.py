"""LogInfo: print a message as `[INFO] [launch.user]: ...`."""
from .. import logging as launch_logging
from ..action import Action
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class LogInfo(Action):

    def __init__(self, *, msg, **kwargs):
        super().__init__(**kwargs)
        self.__msg = normalize_to_list_of_substitutions(msg)
        self.__logger = launch_logging.get_logger('launch.user')

    @property
    def msg(self):
        return self.__msg

    def execute(self, context):
        self.__logger.info(perform_substitutions(context, self.__msg))
