"""PushRosNamespace: prefix the namespace of the Nodes that follow (scoped by GroupAction)."""
from launch.action import Action
from launch.utilities import normalize_to_list_of_substitutions, perform_substitutions

NAMESPACE_KEY = 'ros_namespace'


def join_namespace(base, namespace):
    """An absolute namespace stays; a relative one goes under `base`; the result starts with '/'."""
    if namespace.startswith('/'):
        joined = namespace
    else:
        joined = (base.rstrip('/') + '/' + namespace) if namespace else base
    joined = '/' + joined.strip('/')
    return joined


class PushRosNamespace(Action):

    def __init__(self, namespace, **kwargs):
        super().__init__(**kwargs)
        self.__namespace = normalize_to_list_of_substitutions(namespace)

    def execute(self, context):
        ns = perform_substitutions(context, self.__namespace)
        base = context.launch_configurations.get(NAMESPACE_KEY, '')
        context.launch_configurations[NAMESPACE_KEY] = join_namespace(base, ns)
