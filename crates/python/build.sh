#!/usr/bin/env bash
# Builds the Python package as an abi3 wheel (CPython ≥ 3.9) with maturin into target/wheels/,
# sharing the workspace's target directory (and so its release build of the libraries).
#
#   crates/python/build.sh            # then: pip install target/wheels/neuromotor-*.whl
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
venv="$root/target/python-build"
[ -x "$venv/bin/maturin" ] || { python3 -m venv "$venv" && "$venv/bin/pip" install -q "maturin==1.16.0"; }
rm -f "$root"/target/wheels/neuromotor-*.whl
CARGO_TARGET_DIR="$root/target" "$venv/bin/maturin" build --release -q \
  --manifest-path "$root/crates/python/Cargo.toml" --out "$root/target/wheels"
ls "$root"/target/wheels/neuromotor-*.whl
