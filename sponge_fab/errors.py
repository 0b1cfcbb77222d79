"""Errors that reach the user as one line (exit code 2 for bad input, 1 for a failed stage)."""


class SpongeError(Exception):
    """Base class for errors that are shown to the user without a traceback."""

    exit_code = 1


class DesignError(SpongeError, ValueError):
    """The design file is malformed or describes something that cannot be built.

    The message names the key, the value and the rule that was broken.
    """

    exit_code = 2


class StageError(SpongeError, RuntimeError):
    """A pipeline stage failed on a valid design (exit code 1)."""

    exit_code = 1
