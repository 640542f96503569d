"""Errors of the lab. Bad-input errors subclass ValueError."""

from __future__ import annotations

__all__ = ['BagError', 'ConfigError', 'InertiaLabError']


class InertiaLabError(Exception):
    """Base of every error the lab raises on purpose."""


class ConfigError(InertiaLabError, ValueError):
    """A parameter or config file is invalid; the message names it and its allowed range."""


class BagError(InertiaLabError, ValueError):
    """A bag cannot be opened, read or written."""
