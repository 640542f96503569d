#!/usr/bin/env bash
# README command 1: set up .venv if needed and run the emulated campaign (the main job) on the
# default config. Extra arguments go to `inertia-lab campaign` (see --help).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/bootstrap.sh"
cd "$root"
exec inertia-lab campaign "$@"
