"""The pure packages are typed: ``mypy --strict`` passes on physics, instruments, estimation
and params (and on the modules of the lab they import, which mypy follows and checks too).

mypy reads its configuration from ``setup.cfg`` (``[mypy]``; scipy and yaml have no type hints
and their imports are typed Any). Each run has its own cache under pytest's ``tmp_path``, so
that a fresh clone starts cold and parallel runs share nothing. The contract is shown to cover
all four packages twice: mypy says it checked at least as many source files as they hold, and
a type error planted in each of them (in a copy of the tree) is reported there.

The command-line package (``inertia_lab/cli``) passes plain ``mypy`` (not ``--strict``) with
the same configuration; the modules it imports are followed silently (their types, not their
errors).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ('inertia_lab/physics', 'inertia_lab/instruments', 'inertia_lab/estimation',
            'inertia_lab/params')
CONFIG = 'setup.cfg'


def _mypy(root: Path, cache: Path) -> subprocess.CompletedProcess[str]:
    """``python -m mypy --strict`` on :data:`PACKAGES` of the tree at ``root``."""
    return subprocess.run(
        [sys.executable, '-m', 'mypy', '--strict', '--config-file', CONFIG, '--cache-dir',
         str(cache), '--no-color-output', *PACKAGES],
        cwd=root, capture_output=True, text=True, timeout=600)


def _source_files(root: Path) -> int:
    return sum(len(list((root / package).rglob('*.py'))) for package in PACKAGES)


def test_the_pure_packages_pass_mypy_strict(tmp_path: Path) -> None:
    expected = _source_files(ROOT)
    proc = _mypy(ROOT, tmp_path / 'mypy_cache')
    output = proc.stdout + proc.stderr
    assert proc.returncode == 0, output
    checked = re.search(r'^Success: no issues found in (\d+) source files?$', proc.stdout,
                        re.M)
    assert checked is not None, output
    assert expected >= len(PACKAGES) and int(checked.group(1)) >= expected, output


def test_a_planted_type_error_in_each_package_fails(tmp_path: Path) -> None:
    copy = tmp_path / 'src'
    shutil.copytree(ROOT / 'inertia_lab', copy / 'inertia_lab',
                    ignore=shutil.ignore_patterns('__pycache__'))
    shutil.copy(ROOT / CONFIG, copy / CONFIG)
    planted = []
    for package in PACKAGES:
        target = copy / package / '__init__.py'
        text = target.read_text(encoding='utf8')
        if not text.endswith('\n'):
            text += '\n'
        line = text.count('\n') + 1
        target.write_text(text + "_PLANTED: int = 'not an int'\n", encoding='utf8')
        planted.append(f'{package}/__init__.py:{line}: error: Incompatible types in assignment')
    proc = _mypy(copy, tmp_path / 'mypy_cache')
    output = proc.stdout + proc.stderr
    assert proc.returncode == 1, output
    for error in planted:
        assert error in proc.stdout, output


#: Checked by plain mypy (not --strict), with the same configuration.
CLI = 'inertia_lab/cli'


def test_the_cli_passes_mypy(tmp_path: Path) -> None:
    # --follow-imports=silent: the lab's modules that the CLI imports give it their types, but
    # errors inside them are theirs, not the CLI's (bag, offline and report have some)
    proc = subprocess.run(
        [sys.executable, '-m', 'mypy', '--config-file', CONFIG, '--cache-dir',
         str(tmp_path / 'mypy_cache'), '--follow-imports=silent', '--no-color-output', CLI],
        cwd=ROOT, capture_output=True, text=True, timeout=600)
    output = proc.stdout + proc.stderr
    assert proc.returncode == 0, output
