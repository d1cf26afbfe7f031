"""Comparing a stored run description with the current one, tolerant of settings added since."""
from __future__ import annotations

from typing import Any


def matches_with_defaults(stored: dict[str, Any], current: dict[str, Any], defaults: dict[str, Any]) -> bool:
    """Whether ``stored`` describes the same run as ``current``.

    A key that ``stored`` lacks counts as equal while ``current`` holds its value in ``defaults`` (the
    stored run predates that setting and so ran with its default); nested dicts are compared the same
    way against the matching part of ``defaults``. A key only ``stored`` has never matches.
    """
    if any(key not in current for key in stored):
        return False
    missing = object()
    for key, value in current.items():
        default = defaults.get(key, missing)
        if key not in stored:
            if default is missing or default != value:
                return False
            continue
        old = stored[key]
        if isinstance(old, dict) and isinstance(value, dict):
            if not matches_with_defaults(old, value, default if isinstance(default, dict) else {}):
                return False
        elif old != value:
            return False
    return True


def differing_keys(stored: dict[str, Any], current: dict[str, Any], defaults: dict[str, Any]) -> list[str]:
    """Top-level keys on which ``matches_with_defaults`` fails (for error messages)."""
    return sorted(key for key in set(stored) | set(current)
                  if not matches_with_defaults({k: v for k, v in stored.items() if k == key},
                                               {k: v for k, v in current.items() if k == key}, defaults))
