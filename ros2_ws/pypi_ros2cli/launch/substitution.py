"""The base class of substitutions: text computed when the launch runs."""
from .launch_description_entity import LaunchDescriptionEntity


class SubstitutionFailure(RuntimeError):
    """A substitution could not be performed (e.g. an unknown launch configuration)."""


class Substitution(LaunchDescriptionEntity):

    def perform(self, context):
        raise NotImplementedError

    def describe(self):
        return repr(self)
