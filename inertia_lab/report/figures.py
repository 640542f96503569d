"""Matplotlib for the report's figures: the headless backend, and one way to save a figure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ['DPI', 'pyplot', 'save']

#: Resolution of every figure (dots per inch).
DPI = 110


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed); imported on first use,
    so that the rest of the report loads without matplotlib."""
    # here, not at the top: the report loads without matplotlib
    import matplotlib
    matplotlib.use('Agg', force=True)
    import matplotlib.pyplot as plt  # here too: after use('Agg')
    return plt


def save(fig: Any, path: Path) -> None:
    """Write ``fig`` as PNG to ``path`` and close it. zlib level 1: a few percent larger
    files, several times faster to write than the default level 6."""
    fig.savefig(path, dpi=DPI, pil_kwargs={'compress_level': 1})
    pyplot().close(fig)
