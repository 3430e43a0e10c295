"""A condition decides at launch time whether an action is executed."""


class Condition:

    def __init__(self, *, predicate):
        self._predicate = predicate

    def evaluate(self, context):
        return bool(self._predicate(context))
