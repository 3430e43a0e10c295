"""rclpy.topic_endpoint_info: what `ros2 topic info -v` prints for each endpoint."""
from enum import IntEnum


class TopicEndpointTypeEnum(IntEnum):
    INVALID = 0
    PUBLISHER = 1
    SUBSCRIPTION = 2


class TopicEndpointInfo:

    def __init__(self, *, node_name='', node_namespace='', topic_type='', topic_type_hash='',
                 endpoint_type=TopicEndpointTypeEnum.INVALID, endpoint_gid=None,
                 qos_profile=None):
        self.node_name = node_name
        self.node_namespace = node_namespace
        self.topic_type = topic_type
        self.topic_type_hash = topic_type_hash
        self.endpoint_type = endpoint_type
        self.endpoint_gid = endpoint_gid or []
        self.qos_profile = qos_profile

    def __str__(self):
        gid = '.'.join(format(x, '02x') for x in self.endpoint_gid)
        qos = self.qos_profile
        return '\n'.join([
            f'Node name: {self.node_name}',
            f'Node namespace: {self.node_namespace}',
            f'Topic type: {self.topic_type}',
            f'Topic type hash: {self.topic_type_hash}',
            f'Endpoint type: {self.endpoint_type.name}',
            f'GID: {gid}',
            'QoS profile:',
            f'  Reliability: {qos.reliability.name if qos else "UNKNOWN"}',
            f'  History (Depth): {qos.history.name if qos else "UNKNOWN"} '
            f'({qos.depth if qos else 0})',
            f'  Durability: {qos.durability.name if qos else "UNKNOWN"}',
            '  Lifespan: Infinite',
            '  Deadline: Infinite',
            '  Liveliness: AUTOMATIC',
            '  Liveliness lease duration: Infinite',
        ])
