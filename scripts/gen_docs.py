#!/usr/bin/env python3
"""Print the README's topic, service and parameter tables from the code's registries.

    python scripts/gen_docs.py > /tmp/tables.md

test/test_readme.py checks that README.md contains exactly these tables.
"""

from __future__ import annotations

from inertia_lab.docs import render_tables

if __name__ == '__main__':
    print(render_tables())
