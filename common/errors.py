"""The one error type a user sees: bad input, named by its field, with what to do about it."""


class InputError(ValueError):
    """Invalid input or a case that cannot be built; ``field`` names the input to change.

    The command line prints ``swg: error: FIELD: message`` and exits with status 2.
    """

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field
