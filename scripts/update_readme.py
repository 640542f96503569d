#!/usr/bin/env python3
"""Rewrite the generated tables of docs/reference.md from the code's registries."""

from __future__ import annotations

from pathlib import Path

from inertia_lab.docs import BEGIN, END, render_tables

REFERENCE = Path(__file__).resolve().parents[1] / 'docs' / 'reference.md'

if __name__ == '__main__':
    text = REFERENCE.read_text()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    REFERENCE.write_text(f'{head}{BEGIN}\n{render_tables()}\n{END}{tail}')
