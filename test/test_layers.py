"""The house's layers hold: the import-linter contracts of ``.importlinter`` are kept.

The contracts: rooms import only the rooms below them (side-by-side rooms not each other), the
estimators import no simulator, the pure core, bag and offline import no rclpy, and no
room has an import loop between its modules. This test runs them, and checks that each one
can fail (a contract that a planted wrong import does not break protects nothing).
"""

from __future__ import annotations

import configparser
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / '.importlinter'
CONTRACTS = ('layers', 'independent', 'pure', 'acyclic')


def _lint(root: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """import-linter's own command (``lint-imports``, beside this interpreter) on the
    package under ``root`` with ``root/.importlinter``."""
    command = Path(sys.executable).with_name('lint-imports')
    return subprocess.run([str(command), str(root / '.importlinter'), '--no-cache'],
                          cwd=root, capture_output=True, text=True, env=env)


def test_every_contract_is_kept() -> None:
    sections = configparser.ConfigParser()
    sections.read(CONFIG)
    assert {s.split(':')[-1] for s in sections.sections() if ':contract:' in s} == \
        set(CONTRACTS)
    proc = _lint(ROOT)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert f'Contracts: {len(CONTRACTS)} kept, 0 broken.' in proc.stdout


#: One planted import per contract, each of which must break exactly that contract.
PLANTED = {
    'layers': ('inertia_lab/vehicle_data.py', 'import inertia_lab.lockstep'),  # side by side
    'independent': ('inertia_lab/estimation/line_fit.py', 'import inertia_lab.instruments.rs38'),
    'pure': ('inertia_lab/estimation/line_fit.py', 'import rclpy'),
    'acyclic': ('inertia_lab/offline/params.py', 'import inertia_lab.offline.run'),
}


@pytest.mark.parametrize('contract', CONTRACTS)
def test_a_planted_wrong_import_breaks_its_contract(tmp_path: Path, contract: str) -> None:
    copy = tmp_path / 'src'
    shutil.copytree(ROOT / 'inertia_lab', copy / 'inertia_lab',
                    ignore=shutil.ignore_patterns('__pycache__'))
    shutil.copy(CONFIG, copy / '.importlinter')
    path, line = PLANTED[contract]
    target = copy / path
    target.write_text(target.read_text(encoding='utf8') + f'\n{line}  # noqa\n',
                      encoding='utf8')
    proc = _lint(copy, {'PYTHONPATH': str(copy), 'PATH': '/usr/bin:/bin'})
    assert proc.returncode == 1, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert 'Contracts: 3 kept, 1 broken.' in proc.stdout, proc.stdout[-3000:]
