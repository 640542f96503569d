"""Which parameter file an offline analysis uses."""

from __future__ import annotations

from pathlib import Path

from inertia_lab.params import default_params_file

__all__ = ['BAG_PARAMS_NAME', 'bag_params_file', 'params_file']

#: Name of the effective parameter file a campaign stores in its bag directory.
BAG_PARAMS_NAME = 'lab_params.yaml'


def bag_params_file(bag: str | Path) -> Path | None:
    """The parameter file the lab ran with, stored in the bag directory by the campaign
    (:data:`BAG_PARAMS_NAME`), if there is one."""
    candidate = Path(bag) / BAG_PARAMS_NAME
    return candidate if candidate.is_file() else None


def params_file(path: str | Path | None, bag: str | Path | None = None) -> Path:
    """``path`` if given, else the bag's own parameter file (if ``bag`` has one), else the
    lab's default (:func:`inertia_lab.params.default_params_file`)."""
    if path is not None:
        return Path(path)
    stored = bag_params_file(bag) if bag is not None else None
    return stored if stored is not None else default_params_file()
