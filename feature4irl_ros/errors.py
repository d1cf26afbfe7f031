"""The one base of every error a user can cause (a file, parameter, bag, message or setting).

Entry points report an :class:`InputError` as one line naming the thing and the fix; any other
exception is a bug and keeps its traceback.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: the message names what was wrong and how to fix it."""


class MissingFileError(InputError, FileNotFoundError):
    """A file or folder the user named (or the installation should hold) does not exist."""
