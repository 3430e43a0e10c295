"""The base of everything a LaunchDescription holds."""


class LaunchDescriptionEntity:
    """Something that can be visited; visiting may return more entities to visit."""

    def visit(self, context):
        return None

    def describe_sub_entities(self):
        """Entities held inside this one, for static inspection (e.g. `ros2 launch -s`)."""
        return []
