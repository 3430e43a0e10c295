"""rclpy.timer.Timer: calls back every period, driven by the executor's wait."""
import time


class Timer:

    def __init__(self, callback, callback_group, timer_period_ns, clock, *, context=None,
                 autostart=True):
        self.callback = callback
        self.callback_group = callback_group
        self._clock = clock
        self._context = context
        self._period_ns = int(timer_period_ns)
        self._canceled = not autostart
        self._last_call_ns = time.monotonic_ns()
        self._next_call_ns = self._last_call_ns + self._period_ns
        self._node = None

    @property
    def clock(self):
        return self._clock

    @property
    def timer_period_ns(self):
        return self._period_ns

    @timer_period_ns.setter
    def timer_period_ns(self, value):
        self._period_ns = int(value)
        self.reset()

    def cancel(self):
        self._canceled = True

    def is_canceled(self):
        return self._canceled

    def reset(self):
        self._canceled = False
        self._last_call_ns = time.monotonic_ns()
        self._next_call_ns = self._last_call_ns + self._period_ns
        if self._context is not None:
            self._context._wake_executors()

    def is_ready(self):
        return not self._canceled and time.monotonic_ns() >= self._next_call_ns

    def time_until_next_call(self):
        if self._canceled:
            return None
        return max(self._next_call_ns - time.monotonic_ns(), 0)

    def time_since_last_call(self):
        return time.monotonic_ns() - self._last_call_ns

    def _take(self):
        """Mark the call as made: the next one is a whole period on, skipping missed ones."""
        now = time.monotonic_ns()
        if self._canceled or now < self._next_call_ns:
            return None
        self._last_call_ns = now
        if self._period_ns <= 0:
            self._next_call_ns = now
        else:
            missed = (now - self._next_call_ns) // self._period_ns
            self._next_call_ns += (missed + 1) * self._period_ns
        return True

    def _execute(self, _taken):
        return self.callback()

    def destroy(self):
        if self._node is not None:
            self._node.destroy_timer(self)
        self._canceled = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.destroy()


class Rate:
    """node.create_rate(hz).sleep(): paces a loop that runs outside the executor's thread."""

    def __init__(self, frequency, context):
        self._period = 1.0 / frequency
        self._next = time.monotonic() + self._period
        self._context = context

    def sleep(self):
        import threading
        delay = self._next - time.monotonic()
        self._next = max(self._next + self._period, time.monotonic())
        if delay > 0:
            woken = threading.Event()
            self._context.on_shutdown(woken.set)
            woken.wait(delay)
        if not self._context.ok():
            from rclpy.exceptions import ROSInterruptException
            raise ROSInterruptException()

    def destroy(self):
        pass
