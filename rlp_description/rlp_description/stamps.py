"""builtin_interfaces/Time stamps as integer nanoseconds, the unit nodes compare them in."""


def stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def seconds_ahead(stamp, now_ns):
    """How far `stamp` lies in the future of a clock reading `now_ns`, in seconds."""
    return (stamp_ns(stamp) - now_ns) / 1e9
