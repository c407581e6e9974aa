#!/usr/bin/env bash
# Regenerates the Pinocchio truth tables of crates/robot/tests/data/pinocchio (see truth.py).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv=$here/.venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q pin numpy
"$venv/bin/python" "$here/truth.py"
