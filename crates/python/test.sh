#!/usr/bin/env bash
# Installs the wheel of build.sh into a fresh virtual environment and runs the pytest suite
# against the installed package (not the source tree); Ray is installed for the sweep test's
# local cluster.
#
#   crates/python/test.sh [PYTEST ARGS]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
venv="$root/target/python-test"
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install -q "$root"/target/wheels/neuromotor-*.whl "pytest==8.4.2" "ray==2.52.1"
cd "$root/crates/python/tests"
"$venv/bin/python" -m pytest -q -p no:cacheprovider "$@"
