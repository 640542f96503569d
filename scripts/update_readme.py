#!/usr/bin/env python3
"""Rewrite the generated tables of README.md from the code's registries."""

from __future__ import annotations

from pathlib import Path

from inertia_lab.docs import BEGIN, END, render_tables

README = Path(__file__).resolve().parents[1] / 'README.md'

if __name__ == '__main__':
    text = README.read_text()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    README.write_text(f'{head}{BEGIN}\n{render_tables()}\n{END}{tail}')
