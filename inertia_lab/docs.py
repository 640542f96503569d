"""Markdown tables of every topic, service and parameter, rendered from the registries."""

from __future__ import annotations

from inertia_lab.params.nodes import NODE_SPECS
from inertia_lab.ros.qos import PROFILES, describe
from inertia_lab.topics import SERVICES, TOPICS

__all__ = ['render_tables']


def _cell(text: str) -> str:
    return text.replace('|', '\\|')


def render_tables() -> str:
    """The generated section of docs/reference.md (between the BEGIN/END markers)."""
    lines = ['### Topics', '', '| topic | type | QoS | publisher | meaning |',
             '|---|---|---|---|---|']
    for t in TOPICS:
        lines.append(f'| `{t.name}` | `{t.type}` | {describe(PROFILES[t.qos])} | {t.publisher} | '
                     f'{_cell(t.description)} |')
    lines += ['', '### Services', '', '| service | type | server | meaning |',
              '|---|---|---|---|']
    for s in SERVICES:
        lines.append(f'| `{s.name}` | `{s.type}` | {s.server} | {_cell(s.description)} |')
    for node, specs in NODE_SPECS.items():
        lines += ['', f'### Parameters of `{node}`', '',
                  '| parameter | default | unit | allowed | meaning |', '|---|---|---|---|---|']
        for spec in specs:
            default = spec.default
            shown = ('[' + ', '.join(f'"{d}"' if isinstance(d, str) else f'{d:g}'
                                     for d in default) + ']') if isinstance(default, list) \
                else (f'"{default}"' if isinstance(default, str) else
                      str(default).lower() if isinstance(default, bool) else f'{default:g}')
            lines.append(f'| `{spec.name}` | {shown} | {spec.unit or "–"} | '
                         f'{_cell(spec.allowed())} | {_cell(spec.description)} |')
    return '\n'.join(lines)


BEGIN = ('<!-- BEGIN GENERATED TABLES (scripts/update_readme.py; test/test_readme.py keeps them '
         'in sync) -->')
END = '<!-- END GENERATED TABLES -->'
