"""rclpy.executors: run the callbacks of nodes when their timers, messages and requests are ready.

One wait cycle: wait on a Cyclone WaitSet (every reader's ReadCondition plus a guard condition
that wakes us when entities change or a future completes) no longer than the next timer, then
yield every ready entity once. A flood on one topic therefore cannot starve a timer. The wait
is cut into short slices so that Ctrl-C is handled promptly (Python runs signal handlers only
between bytecodes, not inside a blocking C call).
"""
import inspect
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor

from cyclonedds.core import DDSException
from cyclonedds.core import GuardCondition as DdsGuardCondition
from cyclonedds.core import WaitSet

from rclpy.task import Task
from rclpy.utilities import get_default_context

_SLICE_NS = 100_000_000   # the longest single wait: bounds Ctrl-C latency


class ExternalShutdownException(Exception):
    """The context was shut down while the executor was spinning."""


class ShutdownException(Exception):
    """The executor was shut down while spinning."""


TimeoutException = TimeoutError


class ConditionReachedException(Exception):
    pass


class Executor:

    def __init__(self, *, context=None):
        self._context = get_default_context() if context is None else context
        self._nodes = []
        self._nodes_lock = threading.RLock()
        self._tasks = []
        self._tasks_lock = threading.Lock()
        self._is_shutdown = False
        self._ready = []
        self._waitset = None
        self._wake_guard = None
        self._attached_generation = None
        self._wake_lock = threading.Lock()
        self._context._executors.add(self)

    @property
    def context(self):
        return self._context

    # -- nodes and tasks ------------------------------------------------------------------------

    def add_node(self, node):
        with self._nodes_lock:
            if node in self._nodes:
                return True
            self._nodes.append(node)
            node._executor = self
        self._wake()
        return True

    def remove_node(self, node):
        with self._nodes_lock:
            if node in self._nodes:
                self._nodes.remove(node)
                node._executor = None
        self._wake()

    def get_nodes(self):
        with self._nodes_lock:
            return list(self._nodes)

    def create_task(self, callback, *args, **kwargs):
        task = Task(callback, args, kwargs, executor=self)
        with self._tasks_lock:
            self._tasks.append(task)
        self._wake()
        return task

    def shutdown(self, timeout_sec=None):
        self._is_shutdown = True
        with self._nodes_lock:
            for node in self._nodes:
                node._executor = None
            self._nodes = []
        self._wake()
        return True

    def _wake(self):
        guard = self._wake_guard
        if guard is not None:
            try:
                guard.set(True)
            except Exception:
                pass

    # -- spinning -------------------------------------------------------------------------------

    def spin(self):
        while self._context.ok() and not self._is_shutdown:
            self.spin_once()

    def spin_until_future_complete(self, future, timeout_sec=None):
        if future._executor is None:
            future._set_executor(self)
        future.add_done_callback(lambda _: self._wake())
        if timeout_sec is None or timeout_sec < 0:
            while self._context.ok() and not future.done() and not self._is_shutdown:
                self.spin_once_until_future_complete(future)
            return
        deadline = time.monotonic() + timeout_sec
        while self._context.ok() and not future.done() and not self._is_shutdown:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return
            self.spin_once_until_future_complete(future, remaining)

    def spin_once(self, timeout_sec=None):
        raise NotImplementedError

    def spin_once_until_future_complete(self, future, timeout_sec=None):
        self.spin_once(timeout_sec)

    def _next_ready(self, timeout_sec):
        """The next (entity, node) to run, waiting up to timeout_sec; None on timeout."""
        deadline = None if timeout_sec is None or timeout_sec < 0 else \
            time.monotonic_ns() + int(timeout_sec * 1e9)
        while True:
            if not self._context.ok():
                raise ExternalShutdownException()
            if self._is_shutdown:
                raise ShutdownException()
            while self._ready:
                entity, node = self._ready.pop(0)
                if self._can_run(entity, node):
                    return entity, node
            self._collect_ready(deadline)
            if not self._ready and deadline is not None and time.monotonic_ns() >= deadline:
                return None

    def _can_run(self, entity, node):
        """Still worth running: not finished, not destroyed since it was found ready."""
        if isinstance(entity, Task):
            return not entity.done()
        return node in self._nodes and any(entity in c for c in _entities_of(node))

    def _collect_ready(self, deadline_ns):
        try:
            self._collect_ready_unguarded(deadline_ns)
        except DDSException:
            # A signal handler may shut the context down (deleting its DDS entities) between
            # any two bytecodes of this method: that is a shutdown, not an error.
            if not self._context.ok():
                raise ExternalShutdownException() from None
            raise

    def _collect_ready_unguarded(self, deadline_ns):
        nodes = self.get_nodes()
        self._ensure_waitset(nodes)
        # Reset the wake-up guard before looking at tasks and timers: a wake-up that comes
        # after this point makes the wait below return at once, so none is lost.
        self._wake_guard.set(False)
        with self._tasks_lock:
            self._tasks = [t for t in self._tasks if not t.done()]
            tasks = [t for t in self._tasks if not t.executing()]
        timeout = 0 if tasks else _SLICE_NS
        for node in nodes:
            for timer in node.timers:
                until = timer.time_until_next_call()
                if until is not None:
                    timeout = min(timeout, until)
            if any(g._triggered for g in node.guards):
                timeout = 0
        if deadline_ns is not None:
            timeout = min(timeout, max(deadline_ns - time.monotonic_ns(), 0))
        if timeout > 0:
            self._waitset.wait(timeout)
        ready = [(t, None) for t in tasks]
        for node in nodes:
            ready += [(t, node) for t in node.timers if t.is_ready()]
            ready += [(s, node) for s in node.subscriptions if s._condition.is_triggered()]
            ready += [(g, node) for g in node.guards if g._triggered]
            ready += [(c, node) for c in node.clients if c._condition.is_triggered()]
            ready += [(s, node) for s in node.services if s._condition.is_triggered()]
        self._ready = ready

    def _ensure_waitset(self, nodes):
        participant = self._context._participant
        if self._waitset is None:
            self._waitset = WaitSet(participant)
            self._wake_guard = DdsGuardCondition(participant)
            self._waitset.attach(self._wake_guard)
        generation = (self._context._generation, tuple(id(n) for n in nodes))
        if generation == self._attached_generation:
            return
        for entity in self._waitset.get_entities():
            if entity is not self._wake_guard:
                self._waitset.detach(entity)
        for node in nodes:
            for entity in node.subscriptions + node.clients + node.services:
                self._waitset.attach(entity._condition)
        self._attached_generation = generation

    def _take_and_run(self, entity, node):
        """Take the entity's work (a message, a request, a timer tick) and run its callback."""
        if isinstance(entity, Task):
            entity()
            return
        try:
            taken = entity._take()
        except DDSException:
            if not self._context.ok():
                raise ExternalShutdownException() from None
            raise
        if taken is None:
            return
        self._run_callback(entity, node, taken)

    def _run_callback(self, entity, node, taken):
        result = entity._execute(taken)
        if inspect.iscoroutine(result):   # an `async def` callback: run it as a task
            async def run_coroutine():
                return await result
            self.create_task(run_coroutine)


def _entities_of(node):
    return (node.timers, node.subscriptions, node.guards, node.clients, node.services)


class SingleThreadedExecutor(Executor):
    """Runs one callback at a time, in the thread that spins."""

    def spin_once(self, timeout_sec=None):
        try:
            ready = self._next_ready(timeout_sec)
        except ShutdownException:
            return
        if ready is not None:
            self._take_and_run(*ready)


class MultiThreadedExecutor(Executor):
    """Runs callbacks on a thread pool; callback groups decide what may overlap."""

    def __init__(self, num_threads=None, *, context=None):
        super().__init__(context=context)
        if num_threads is None:
            num_threads = os.cpu_count() or 2
        self._pool = ThreadPoolExecutor(max_workers=num_threads)
        self._idle = threading.Condition()

    def spin_once(self, timeout_sec=None):
        try:
            ready = self._next_ready(timeout_sec)
        except ShutdownException:
            return
        if ready is None:
            return
        entity, node = ready
        if isinstance(entity, Task):
            self._pool.submit(entity)
            return
        group = entity.callback_group
        if not group.beginning_execution(entity):
            with self._idle:
                self._idle.wait(0.001)   # the group is busy: let its callback finish
            return
        try:
            taken = entity._take()
        except Exception as e:
            group.ending_execution(entity)
            if isinstance(e, DDSException) and not self._context.ok():
                raise ExternalShutdownException() from None
            raise
        if taken is None:
            group.ending_execution(entity)
            return

        def run():
            try:
                self._run_callback(entity, node, taken)
            finally:
                group.ending_execution(entity)
                self._wake()
                with self._idle:
                    self._idle.notify_all()
        self._pool.submit(run)

    def shutdown(self, timeout_sec=None):
        super().shutdown(timeout_sec)
        self._pool.shutdown(wait=timeout_sec is None or timeout_sec > 0)
        return True
