"""rclpy.guard_condition.GuardCondition: wakes the executor to run a callback."""


class GuardCondition:

    def __init__(self, callback, callback_group, context=None):
        self.callback = callback
        self.callback_group = callback_group
        self._context = context
        self._triggered = False
        self._node = None

    def trigger(self):
        self._triggered = True
        if self._context is not None:
            self._context._wake_executors()

    def _take(self):
        if not self._triggered:
            return None
        self._triggered = False
        return True

    def _execute(self, _taken):
        if self.callback is not None:
            return self.callback()

    def destroy(self):
        if self._node is not None:
            self._node.destroy_guard_condition(self)
