"""The README is a front door with the two set-up commands; docs/ documents every topic,
service and parameter exactly as the code has them."""

from __future__ import annotations

from pathlib import Path

from inertia_lab.docs import BEGIN, END, render_tables
from inertia_lab.params.nodes import NODE_SPECS
from inertia_lab.topics import SERVICES, TOPICS

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / 'README.md').read_text()
REFERENCE = (ROOT / 'docs' / 'reference.md').read_text()
DOCS = README + ''.join(p.read_text() for p in sorted((ROOT / 'docs').glob('*.md')))


def test_generated_tables_are_up_to_date() -> None:
    section = REFERENCE.split(BEGIN, 1)[1].split(END, 1)[0].strip()
    assert section == render_tables().strip(), 'run scripts/update_readme.py'


def test_every_topic_service_and_parameter_is_named() -> None:
    for item in (*TOPICS, *SERVICES):
        assert f'`{item.name}`' in REFERENCE
    for specs in NODE_SPECS.values():
        for spec in specs:
            assert f'`{spec.name}`' in REFERENCE


def test_readme_gives_exactly_two_setup_commands_that_exist() -> None:
    setup = README.split('## Set-up', 1)[1].split('```bash', 1)[1].split('```', 1)[0]
    commands = [line.split('#')[0].strip() for line in setup.strip().splitlines()]
    assert commands == ['scripts/run-campaign.sh', 'scripts/test.sh']
    root = Path(__file__).resolve().parents[1]
    for command in commands:
        assert (root / command).stat().st_mode & 0o111
    assert 'scripts/test.sh' in (root / '.ci' / 'run').read_text()


def test_the_readme_is_a_front_door_that_links_every_page() -> None:
    assert len(README.splitlines()) <= 200
    for page in sorted((ROOT / 'docs').glob('*.md')):
        assert f'(docs/{page.name})' in README, page.name
    for line in README.splitlines():
        for part in line.split('](')[1:]:
            target = part.split(')', 1)[0]
            if not target.startswith(('http', '#')):
                assert (ROOT / target).exists(), target
