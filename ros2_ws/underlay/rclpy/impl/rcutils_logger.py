"""Where rclpy keeps its logger class; re-exported for code that imports it from here."""
from rclpy.logging import RcutilsLogger  # noqa: F401 (re-exported)
