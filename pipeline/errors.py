"""The project's one exception type for input that a user can fix."""

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad input: a wrong file, an impossible option, a shape the method cannot take.

    The message is one line that names the problem (and the file, when there is one)
    and, where it can, says how to fix it. The command line prints it without a
    traceback and exits with status 2.
    """
