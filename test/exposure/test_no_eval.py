"""Exposure: no CLI evaluates user text.

Static: under ``inertia_lab/`` and ``scripts/`` no ``eval``/``exec``/``compile`` of anything
but a literal, no pickle/marshal/shelve, no ``allow_pickle=True``, no shell (``shell=True``,
``os.system``, ``os.popen``, ``subprocess.getoutput``).
Behavioural: the options that take expressions-looking text treat it as names or numbers:
``topic echo --field`` (a message's field names; ``__class__`` and ``__import__(...)`` are
clean errors), the numeric options (parsed, never evaluated), ``bag play --remap`` (topic names).
"""

from __future__ import annotations

import ast
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from inertia_lab.errors import InertiaLabError

ROOT = Path(__file__).resolve().parents[2]
_EVAL = {'eval', 'exec', 'compile', '__import__'}
_MODULES = {'pickle', 'cPickle', '_pickle', 'marshal', 'shelve', 'dill', 'cloudpickle',
            'jsonpickle'}
_SHELL = {('os', 'system'), ('os', 'popen'), ('subprocess', 'getoutput'),
          ('subprocess', 'getstatusoutput'), ('os', 'execl'), ('os', 'execlp'),
          ('os', 'spawnl'), ('os', 'spawnlp')}


def evaluation_uses(source: str, name: str = '<source>') -> list[str]:
    """``file:line: what`` for every place ``source`` evaluates text or unpickles data."""
    found = []
    for node in ast.walk(ast.parse(source)):
        where = f'{name}:{getattr(node, "lineno", 0)}'
        if isinstance(node, ast.Import):
            found += [f'{where}: import {a.name}' for a in node.names
                      if a.name.split('.')[0] in _MODULES]
        elif isinstance(node, ast.ImportFrom) and node.module and \
                node.module.split('.')[0] in _MODULES:
            found.append(f'{where}: from {node.module} import ...')
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        if isinstance(func, ast.Name) and func.id in _EVAL and not (
                node.args and isinstance(node.args[0], ast.Constant)):
            found.append(f'{where}: {func.id}() of non-literal text')
        if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name) and \
                (func.value.id, func.attr) in _SHELL:
            found.append(f'{where}: {func.value.id}.{func.attr}()')
        for keyword in node.keywords:
            if keyword.arg in ('shell', 'allow_pickle') and not (
                    isinstance(keyword.value, ast.Constant) and keyword.value.value is False):
                found.append(f'{where}: {keyword.arg}={ast.unparse(keyword.value)}')
    return found


def _sources() -> Iterator[Path]:
    for top in ('inertia_lab', 'scripts'):
        yield from sorted((ROOT / top).rglob('*.py'))


def test_no_module_evaluates_text_unpickles_or_runs_a_shell() -> None:
    files = list(_sources())
    assert len(files) > 20
    found = [hit for f in files
             for hit in evaluation_uses(f.read_text('utf8'), str(f.relative_to(ROOT)))]
    assert not found, found


@pytest.mark.parametrize('source', [
    'eval(text)\n', 'exec(code)\n', "compile(text, 'x', 'eval')\n", '__import__(name)\n',
    'import pickle\n', 'from marshal import loads\n', 'import shelve\n',
    'import subprocess\nsubprocess.run(cmd, shell=True)\n',
    'import subprocess\nsubprocess.Popen(cmd, shell=flag)\n',
    'import os\nos.system(cmd)\n', 'import os\nos.popen(cmd)\n',
    'import numpy as np\nnp.load(f, allow_pickle=True)\n',
])
def test_the_static_check_flags_each_form(source: str) -> None:
    assert evaluation_uses(source), source


def test_the_static_check_passes_literals_and_safe_calls() -> None:
    source = ("eval('1 + 1')\nimport re\nre.compile(pattern)\n"
              "import subprocess\nsubprocess.run([exe, '-m', 'x'], shell=False)\n"
              'import ast\nast.literal_eval(text)\n')
    assert evaluation_uses(source) == []


# -- behavioural ------------------------------------------------------------------------------
CODE = "__import__('os').system('touch {marker}')"


def _lab(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', 'inertia_lab.cli.main', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)


def _one_clean_error(proc: subprocess.CompletedProcess[str]) -> str:
    assert proc.returncode in (1, 2), (proc.returncode, proc.stdout, proc.stderr)
    assert 'Traceback' not in proc.stderr, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith('ERROR: ') or ': error: ' in last, proc.stderr
    return last


def test_expression_text_in_cli_options_is_refused_not_run(tmp_path: Path) -> None:
    marker = tmp_path / 'pwned'
    code = CODE.format(marker=marker)
    talker = str(ROOT.parent / 'shared' / 'peer-bags' / 'talker')
    procs = {
        'field': _lab('topic', 'echo', '/x', '--field', code, '--once'),
        'speed': _lab('campaign', '--speed', code),
        'drops': _lab('campaign', '--drops', code),
        'rate': _lab('bag', 'play', talker, '--rate', code),
        'remap': _lab('bag', 'play', talker, '--remap', f'{code}:=/y'),
        'window': _lab('topic', 'hz', '/x', '--window', code),
    }
    lines = {key: _one_clean_error(proc) for key, proc in procs.items()}
    assert 'is not a field name' in lines['field']
    assert 'OLD:=NEW' in lines['remap']
    assert not marker.exists()


def test_field_paths_are_message_field_names_only() -> None:
    from std_msgs.msg import Header

    from inertia_lab.ros.introspect import get_field
    msg = Header(frame_id='rig')
    msg.stamp.sec = 12
    assert get_field(msg, 'frame_id') == 'rig'          # the positive control
    assert get_field(msg, 'stamp.sec') == 12
    for path in ('__class__', 'stamp.__class__', '__init__.__globals__', 'stamp.sec.real',
                 "__import__('os')", 'get_fields_and_field_types', '_frame_id', ''):
        with pytest.raises(InertiaLabError, match='has no field'):
            get_field(msg, path)


@pytest.fixture()
def latched_text() -> Iterator[str]:
    """A latched std_msgs/String topic published by the test (own context, spun in a
    thread)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import String

    from inertia_lab.ros.qos import LATCHED
    from inertia_lab.ros.runner import spin_in_thread
    context = Context()
    rclpy.init(context=context)
    node = Node('exposure_test', context=context)
    topic = '/exposure_test/text'
    node.create_publisher(String, topic, LATCHED).publish(String(data='hello'))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        with spin_in_thread(executor, period_s=0.02):
            time.sleep(0.2)
            yield topic
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_topic_echo_of_a_dunder_field_is_a_clean_error(latched_text: str) -> None:
    ok = _lab('topic', 'echo', latched_text, '--once', '--field', 'data', '--duration', '20')
    assert ok.returncode == 0 and ok.stdout.startswith('hello'), (ok.stdout, ok.stderr)
    bad = _lab('topic', 'echo', latched_text, '--once', '--field', '__class__',
               '--duration', '20')
    line = _one_clean_error(bad)
    assert "has no field '__class__'" in line and bad.stdout == ''
