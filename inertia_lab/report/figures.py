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
    """Lay ``fig`` out (``tight_layout``), write it as PNG to ``path`` and close it.

    The figure is drawn once: ``tight_layout`` leaves a placeholder layout engine behind,
    and with any engine set ``savefig`` draws the whole figure once more before it renders
    (about a third of the time of a figure); it is dropped after the layout is done. zlib
    level 1: a few percent larger files, several times faster to write than level 6."""
    fig.tight_layout()
    fig.set_layout_engine(None)
    fig.savefig(path, dpi=DPI, pil_kwargs={'compress_level': 1})
    pyplot().close(fig)
