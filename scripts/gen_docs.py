#!/usr/bin/env python3
"""Print the topic, service and parameter tables of docs/reference.md from the code's registries.

    python scripts/gen_docs.py > /tmp/tables.md

test/test_readme.py checks that docs/reference.md contains exactly these tables
(scripts/update_readme.py writes them there).
"""

from __future__ import annotations

from inertia_lab.docs import render_tables

if __name__ == '__main__':
    print(render_tables())
