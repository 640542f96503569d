#!/usr/bin/env bash
# README command 2 (and CI): set up .venv if needed and run the whole test suite.
# On two or more usable CPUs the suite runs in two pytest-xdist workers: one takes every test
# that starts the lab's processes, one after the other; both share the in-process tests
# (test/conftest.py). Pinned to one core (taskset -c 0) it runs in one process.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/bootstrap.sh"
cd "$root"
cpus="$(python -c 'import os; print(len(os.sched_getaffinity(0)))')"
if [ "$cpus" -ge 2 ]; then
  exec python -m pytest -n 2 --dist loadgroup "$@"
fi
exec python -m pytest "$@"
