"""The one exception type for bad input: it names the field and what is allowed."""


class InputError(ValueError):
    """Raised before any work starts when an input is invalid.

    ``str(err)`` is a one-line message of the form ``FIELD: problem (allowed: ...)``, which the
    CLI prints as it is, without a traceback.
    """

    def __init__(self, field, problem, allowed=None):
        self.field = field
        self.problem = problem
        self.allowed = allowed
        msg = f"{field}: {problem}"
        if allowed:
            msg += f" (allowed: {allowed})"
        super().__init__(msg)
