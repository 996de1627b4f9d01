"""Errors with one-line messages that say what to change (user mistakes) or what broke (internal)."""


class AppelError(Exception):
    """Base of every error the workbench raises on purpose. str(e) is one line for the user."""

    exit_code = 1


class InputError(AppelError):
    """A user's mistake: bad file, bad option, impossible camera. The message says what to change."""

    exit_code = 2


class InternalError(AppelError):
    """A failure of ours, not the user's."""

    exit_code = 1


class CoreMissingError(AppelError):
    """The compiled core is missing or stale; the message names the command that builds it."""

    exit_code = 2
