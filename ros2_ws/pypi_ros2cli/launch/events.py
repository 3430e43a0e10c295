"""The events this launch implementation understands."""


class Shutdown:
    """Ask the launch service to stop every process and exit."""

    def __init__(self, *, reason='reason not given', due_to_sigint=False):
        self.reason = reason
        self.due_to_sigint = due_to_sigint
