"""The QoS profiles the graph agrees on."""
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

# Camera frames: best effort, keep last; a late frame is worth less than the next one.
SENSOR_QOS = qos_profile_sensor_data
# Everything else: reliable, depth 10 (reaches reliable and best-effort subscribers alike).
DEFAULT_DEPTH = 10
# /rlp/episode: latched, so a node that joins late still learns the current episode.
EPISODE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
