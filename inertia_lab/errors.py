"""Errors of the lab. Bad-input errors subclass ValueError."""

from __future__ import annotations

__all__ = ['BagError', 'ConfigError', 'InertiaLabError', 'LabTimeoutError', 'OperatorError']


class InertiaLabError(Exception):
    """Base of every error the lab raises on purpose."""


class ConfigError(InertiaLabError, ValueError):
    """A parameter or config file is invalid; the message names it and its allowed range."""


class BagError(InertiaLabError, ValueError):
    """A bag cannot be opened, read or written."""


class OperatorError(InertiaLabError):
    """The lab did not do what the campaign's operator asked: a node died, stopped or holds
    lab time without progress, or a command was refused."""


class LabTimeoutError(OperatorError):
    """What the operator waited for did not happen within the lab time allowed for it."""
