"""IfCondition / UnlessCondition over a substitution that reads 'true'/'false' (or '1'/'0')."""
from ..condition import Condition
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class InvalidConditionExpressionError(ValueError):

    def __init__(self, expression):
        super().__init__(
            f"invalid condition expression '{expression}': expected 'true' or 'false' "
            "(case-insensitive) or '1' or '0'")


def evaluate_condition_expression(context, expression):
    text = perform_substitutions(context, expression).strip().lower()
    if text in ('true', '1'):
        return True
    if text in ('false', '0'):
        return False
    raise InvalidConditionExpressionError(text)


class IfCondition(Condition):

    def __init__(self, predicate_expression):
        expression = normalize_to_list_of_substitutions(predicate_expression)
        super().__init__(predicate=lambda ctx: evaluate_condition_expression(ctx, expression))


class UnlessCondition(Condition):

    def __init__(self, predicate_expression):
        expression = normalize_to_list_of_substitutions(predicate_expression)
        super().__init__(predicate=lambda ctx: not evaluate_condition_expression(ctx, expression))


class LaunchConfigurationEquals(Condition):

    def __init__(self, launch_configuration_name, expected_value):
        def predicate(ctx):
            value = ctx.launch_configurations.get(launch_configuration_name)
            return value == (None if expected_value is None else perform_substitutions(
                ctx, normalize_to_list_of_substitutions(expected_value)))
        super().__init__(predicate=predicate)


__all__ = [
    'IfCondition', 'InvalidConditionExpressionError', 'LaunchConfigurationEquals',
    'UnlessCondition', 'evaluate_condition_expression',
]
