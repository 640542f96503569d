"""A node's state on disk, so that a node restarted after a crash picks up where it stopped.

Transient-local ("latched") topics do not survive their publisher: the history a late
subscriber gets is held by the publishing process, and a SIGKILLed process takes it along (a
restarted node that subscribes to its own latched topics receives nothing; measured). The
state a restart needs is therefore also written to a file, the node's ``state_file`` parameter
('' = none): JSON, replaced atomically (written beside, fsynced, renamed), so that a kill at
any instant leaves the previous or the new state, never a torn one. Pure: no rclpy.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from inertia_lab.errors import ConfigError

__all__ = ['StateFile']

#: Layout version of the files.
VERSION = 1


class StateFile:
    """The state file of node ``node`` at ``path`` ('' or None: no file, nothing kept).

    :meth:`load` returns the state the previous instance saved (None if there is none), and
    :meth:`save` replaces it.
    """

    def __init__(self, path: str | os.PathLike[str] | None, node: str) -> None:
        self.path = Path(path) if path not in (None, '') else None
        self.node = node
        self.writes = 0
        #: A save failed (and was reported): :meth:`save_or_report` reports only the first.
        self.failed = False

    @property
    def enabled(self) -> bool:
        """True if a file is configured."""
        return self.path is not None

    def load(self) -> dict[str, Any] | None:
        """The saved state, or None (no file configured, or none written yet).

        Raises:
            ConfigError: the file is not a state of this node (names the file and why).
        """
        if self.path is None or not self.path.exists():
            return None
        try:
            doc = json.loads(self.path.read_text(encoding='utf-8'))
        except (OSError, ValueError) as err:
            raise ConfigError(f"parameter 'state_file' = '{self.path}' cannot be read as a "
                              f'state file: {err}') from None
        if not isinstance(doc, dict) or doc.get('node') != self.node \
                or doc.get('version') != VERSION or not isinstance(doc.get('state'), dict):
            raise ConfigError(f"parameter 'state_file' = '{self.path}' holds no version "
                              f"{VERSION} state of {self.node} (node: {doc.get('node')!r})"
                              if isinstance(doc, dict) else
                              f"parameter 'state_file' = '{self.path}' is not a state file")
        return dict(doc['state'])

    def save(self, state: dict[str, Any]) -> None:
        """Replace the saved state (atomically; a no-op without a file)."""
        if self.path is None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(self.path.name + '.tmp')
        text = json.dumps({'node': self.node, 'version': VERSION, 'state': state})
        with open(tmp, 'w', encoding='utf-8') as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, self.path)
        self.writes += 1

    def save_or_report(self, state: dict[str, Any], report: Callable[[str], object]) -> bool:
        """:meth:`save`; if it fails, say why through ``report`` (e.g. a logger's ``error``),
        once per instance - a node goes on measuring without its file. True if saved."""
        try:
            self.save(state)
        except (OSError, TypeError, ValueError) as err:
            if not self.failed:
                self.failed = True
                report(f'cannot write the state file: {err}')
            return False
        return True
