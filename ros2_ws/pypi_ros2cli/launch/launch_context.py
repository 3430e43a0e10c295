"""Per-run state read by actions and substitutions: configurations, environment, service."""
import os


class LaunchContext:

    def __init__(self, *, argv=None, noninteractive=False):
        self.argv = list(argv or [])
        self.noninteractive = noninteractive
        self.launch_configurations = {}
        self.environment = os.environ.copy()
        self.locals = {}
        self.is_shutdown = False
        self._configuration_stack = []
        self._service = None  # set by LaunchService

    # Scopes: GroupAction pushes before and pops after its actions.
    def _push_launch_configurations(self):
        self._configuration_stack.append(dict(self.launch_configurations))

    def _pop_launch_configurations(self):
        self.launch_configurations = self._configuration_stack.pop()

    def extend_locals(self, values):
        self.locals.update(values)

    def get_locals_as_dict(self):
        return dict(self.locals)

    @property
    def launch_service(self):
        return self._service

    def emit_event_sync(self, event):
        """Events reduce to the one this launch uses: a request to shut down."""
        from .events import Shutdown
        if isinstance(event, Shutdown) and self._service is not None:
            self._service.shutdown(reason=event.reason)
