"""The one error type that embevo's tools turn into a clear message instead of a traceback."""


class EmbevoError(ValueError):
    """Bad input (a file, a key, a line, a value) explained in one sentence.

    The message names where the problem is (file and line or key) and what was expected.
    The command line prints it and exits with status 2.
    """
