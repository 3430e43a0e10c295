"""ParameterValue and ParameterFile: parameter values and files given by substitutions."""
from launch.utilities import (
    is_substitution_like, normalize_to_list_of_substitutions, perform_substitutions, perform_typed)


class ParameterValue:
    """A parameter value; with value_type=str the text is never read as YAML (so '1' stays '1')."""

    def __init__(self, value, *, value_type=None):
        self.value = value
        self.value_type = value_type

    def evaluate(self, context):
        if is_substitution_like(self.value) or isinstance(self.value, str):
            if self.value_type is str:
                return perform_substitutions(context, normalize_to_list_of_substitutions(
                    self.value))
            value = perform_typed(context, normalize_to_list_of_substitutions(self.value))
        else:
            value = self.value
        return self.value_type(value) if self.value_type is not None else value


class ParameterFile:
    """A YAML parameters file given by path (possibly with substitutions)."""

    def __init__(self, param_file, *, allow_substs=False):
        self.param_file = param_file
        self.allow_substs = allow_substs

    def evaluate(self, context):
        path = perform_substitutions(context, normalize_to_list_of_substitutions(self.param_file))
        if not self.allow_substs:
            return path
        # With allow_substs, $(var name) in the file is replaced by launch configurations.
        import re
        import tempfile
        with open(path, encoding='utf-8') as f:
            text = f.read()
        text = re.sub(r'\$\(var ([^)]+)\)',
                      lambda m: context.launch_configurations[m.group(1).strip()], text)
        fd, out = tempfile.mkstemp(prefix='launch_params_', suffix='.yaml')
        with open(fd, 'w', encoding='utf-8') as f:
            f.write(text)
        context.launch_service.add_temp_file(out)
        return out
