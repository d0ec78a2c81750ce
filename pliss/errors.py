"""The project's exception types.

Every error caused by what a user passed in (a file, a field, an argument) is a
:class:`PlissInputError`. It subclasses :class:`ValueError`, so ordinary
``except ValueError`` code keeps working, and the command line turns it into a
one-line message and exit status 2.
"""


class PlissError(Exception):
    """Base class of the errors PLISS raises on purpose."""


class PlissInputError(PlissError, ValueError):
    """Bad input: the message names the file, field or argument, what was expected and what came.

    Parameters
    ----------
    message : str
        What was expected and what arrived.
    source : str, optional
        The file (and, where it helps, the row or field) the bad value came from. It is
        prefixed to the message as ``source: message``.
    """

    def __init__(self, message: str, *, source: str | None = None):
        self.source = source
        super().__init__(f"{source}: {message}" if source else message)
