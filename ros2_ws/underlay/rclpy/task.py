"""rclpy.task: Future (a result that arrives later) and Task (a coroutine run by an executor)."""
import inspect
import threading


class Future:
    """Represents the outcome of a task in the future; `result()` does not block."""

    def __init__(self, *, executor=None):
        self._state = 'pending'
        self._result = None
        self._exception = None
        self._exception_fetched = False
        self._callbacks = []
        self._lock = threading.Lock()
        self._executor = executor

    def __await__(self):
        while not self.done():
            yield
        return self.result()

    def cancel(self):
        with self._lock:
            if self._state == 'pending':
                self._state = 'cancelled'
        self._schedule_or_invoke_done_callbacks()

    def cancelled(self):
        return self._state == 'cancelled'

    def done(self):
        return self._state != 'pending'

    def result(self):
        if self._exception is not None:
            self._exception_fetched = True
            raise self._exception
        return self._result

    def exception(self):
        self._exception_fetched = True
        return self._exception

    def set_result(self, result):
        with self._lock:
            self._result = result
            self._state = 'finished'
        self._schedule_or_invoke_done_callbacks()

    def set_exception(self, exception):
        with self._lock:
            self._exception = exception
            self._exception_fetched = False
            self._state = 'finished'
        self._schedule_or_invoke_done_callbacks()

    def _schedule_or_invoke_done_callbacks(self):
        with self._lock:
            callbacks, self._callbacks = self._callbacks, []
        executor = self._executor
        for callback in callbacks:
            if executor is not None:
                executor.create_task(callback, self)
            else:
                try:
                    callback(self)
                except Exception as e:  # a bad callback must not break the others
                    import sys
                    print(f'Unhandled exception in done callback: {e!r}', file=sys.stderr)
        if executor is not None:
            executor._wake()

    def _set_executor(self, executor):
        self._executor = executor

    def add_done_callback(self, callback):
        invoke = False
        with self._lock:
            if self._state == 'pending':
                self._callbacks.append(callback)
            else:
                invoke = True
        if invoke:
            if self._executor is not None:
                self._executor.create_task(callback, self)
                self._executor._wake()
            else:
                callback(self)

    def remove_done_callback(self, callback):
        with self._lock:
            try:
                self._callbacks.remove(callback)
                return True
            except ValueError:
                return False


class Task(Future):
    """A Future that runs a callable (or steps a coroutine) when its executor calls it."""

    def __init__(self, handler, args=None, kwargs=None, executor=None):
        super().__init__(executor=executor)
        self._handler = handler
        self._args = args or ()
        self._kwargs = kwargs or {}
        if inspect.iscoroutinefunction(handler):
            self._handler = handler(*self._args, **self._kwargs)
            self._args = self._kwargs = None
        self._executing = False
        self._task_lock = threading.Lock()

    def __call__(self):
        if self.done() or self._executing or not self._task_lock.acquire(blocking=False):
            return
        try:
            if self.done():
                return
            self._executing = True
            if inspect.iscoroutine(self._handler):
                try:
                    self._handler.send(None)
                except StopIteration as e:
                    self.set_result(e.value)
                    self._complete_task()
                except Exception as e:
                    self.set_exception(e)
                    self._complete_task()
            else:
                try:
                    self.set_result(self._handler(*self._args, **self._kwargs))
                except Exception as e:
                    self.set_exception(e)
                self._complete_task()
            self._executing = False
        finally:
            self._task_lock.release()

    def _complete_task(self):
        self._handler = None
        self._args = None
        self._kwargs = None

    def executing(self):
        return self._executing
