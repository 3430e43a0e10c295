"""Helpers that turn SomeSubstitutionsType into strings at launch time."""
import os
import pathlib

from .substitution import Substitution


def normalize_to_list_of_substitutions(subs):
    """A str, Path, Substitution or an iterable of those, as a list of Substitutions."""
    from .substitutions.text_substitution import TextSubstitution

    def one(item):
        if isinstance(item, Substitution):
            return item
        if isinstance(item, (str, pathlib.PurePath)):
            return TextSubstitution(text=os.fspath(item))
        raise TypeError(
            f"Failed to normalize given item of type '{type(item).__name__}', "
            "when only 'str' or 'launch.Substitution' were expected.")

    if isinstance(subs, (str, pathlib.PurePath, Substitution)):
        return [one(subs)]
    return [one(s) for s in subs]


def perform_substitutions(context, subs):
    """Perform each substitution and concatenate the results."""
    return ''.join(s.perform(context) for s in normalize_to_list_of_substitutions(subs))


def is_substitution_like(value):
    """True for a Substitution or a non-empty list made only of str and Substitutions."""
    if isinstance(value, Substitution):
        return True
    if isinstance(value, (list, tuple)) and value:
        return (all(isinstance(v, (str, Substitution)) for v in value)
                and any(isinstance(v, Substitution) for v in value))
    return False


def perform_typed(context, value):
    """A plain value stays as it is; substitutions become text read as YAML ("true" -> True)."""
    if not is_substitution_like(value):
        return value
    import yaml
    text = perform_substitutions(context, value)
    try:
        parsed = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    # Only scalars are reinterpreted; a string that looks like a mapping stays a string.
    return parsed if isinstance(parsed, (bool, int, float, str)) else text
