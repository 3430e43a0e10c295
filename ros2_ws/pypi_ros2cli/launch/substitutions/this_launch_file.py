"""The path (or directory) of the launch file being included."""
import os

from ..substitution import Substitution, SubstitutionFailure


class ThisLaunchFile(Substitution):

    def perform(self, context):
        path = context.locals.get('current_launch_file_path')
        if path is None:
            raise SubstitutionFailure('ThisLaunchFile used outside of a launch file')
        return path


class ThisLaunchFileDir(Substitution):

    def perform(self, context):
        return os.path.dirname(ThisLaunchFile().perform(context))
