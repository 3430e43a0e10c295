"""str(eval(expression)) with the math module available, as in ROS 2."""
import math

from ..substitution import Substitution
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions


class PythonExpression(Substitution):

    def __init__(self, expression):
        self.__expression = normalize_to_list_of_substitutions(expression)

    def perform(self, context):
        code = perform_substitutions(context, self.__expression)
        return str(eval(code, {'math': math, **vars(math)}))
