"""The project's one exception type for input that a user can fix, and its one-line form."""

__all__ = ["InputError", "one_line"]


class InputError(ValueError):
    """Bad input: a wrong file, an impossible option, a shape the method cannot take.

    The message is one line that names the problem (and the file, when there is one)
    and, where it can, says how to fix it. The command line prints it without a
    traceback and exits with status 2.
    """


def one_line(text):
    """A message (or an exception) on one line, whatever a library put in it: its lines joined by '; '.

    Examples
    --------
    >>> one_line("cannot read it\\n  truncated file\\n")
    'cannot read it; truncated file'
    """
    lines = [line.strip() for line in str(text).strip().splitlines() if line.strip()]
    return "; ".join(lines) if lines else type(text).__name__ if isinstance(text, BaseException) else ""
