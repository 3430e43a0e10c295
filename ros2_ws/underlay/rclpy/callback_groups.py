"""Callback groups: which callbacks the multi-threaded executor may run at the same time."""
import threading


class CallbackGroup:

    def __init__(self):
        self.entities = set()

    def add_entity(self, entity):
        self.entities.add(entity)

    def has_entity(self, entity):
        return entity in self.entities

    def can_execute(self, entity):
        raise NotImplementedError

    def beginning_execution(self, entity):
        raise NotImplementedError

    def ending_execution(self, entity):
        raise NotImplementedError


class ReentrantCallbackGroup(CallbackGroup):
    """Any number of this group's callbacks may run at once."""

    def can_execute(self, entity):
        return True

    def beginning_execution(self, entity):
        return True

    def ending_execution(self, entity):
        pass


class MutuallyExclusiveCallbackGroup(CallbackGroup):
    """At most one of this group's callbacks runs at a time."""

    def __init__(self):
        super().__init__()
        self._active = None
        self._lock = threading.Lock()

    def can_execute(self, entity):
        with self._lock:
            return self._active is None

    def beginning_execution(self, entity):
        with self._lock:
            if self._active is None:
                self._active = entity
                return True
        return False

    def ending_execution(self, entity):
        with self._lock:
            self._active = None
