#!/usr/bin/env python3
"""Write config/foxglove_layout.json, the layout of ``inertia-lab view`` for Foxglove's
*Import layout* (built with ``foxglove.layouts``; test/view/test_layout.py checks the file is
what this prints)."""

from __future__ import annotations

import sys
from pathlib import Path

from inertia_lab.view.layout import layout_json

OUT = Path(__file__).resolve().parents[1] / 'config' / 'foxglove_layout.json'

if __name__ == '__main__':
    if '--check' in sys.argv[1:]:
        sys.exit(0 if OUT.read_text(encoding='utf-8') == layout_json() else 1)
    OUT.write_text(layout_json(), encoding='utf-8')
    print(f'wrote {OUT}')
