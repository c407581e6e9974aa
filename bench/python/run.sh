#!/usr/bin/env bash
# neuromotor from Python vs a Python loop over Pinocchio's bindings: RNEA on 10⁵ states of each
# shipped real description file (xArm 7, Panda + hand, UR5e + Robotiq 2F-85), loaded at run time. Builds the neuromotor wheel (crates/python/build.sh), installs it with
# Pinocchio (`pin` from PyPI) and numpy into bench/python/.venv, and runs rnea.py.
#
#   bench/python/run.sh [STATES] [REPS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
"$root/crates/python/build.sh" >/dev/null
venv=$here/.venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q pin numpy
"$venv/bin/pip" install -q --force-reinstall --no-deps "$root"/target/wheels/neuromotor-*.whl
"$venv/bin/python" "$here/rnea.py" "${1:-100000}" "${2:-3}"
