"""Errors and warnings of bag input/output."""

from __future__ import annotations

from feature4irl_ros.errors import InputError


class BagError(InputError):
    """A bag that cannot be read or written as asked; the message names the file/topic and the fix."""


class BagDamageWarning(UserWarning):
    """A damaged bag (e.g. a recorder killed with SIGKILL) was read up to its last complete chunk."""
