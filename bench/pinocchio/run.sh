#!/usr/bin/env bash
# neuromotor vs Pinocchio: RNEA, ABA and CRBA on the same 7-DOF URDF and the same states, one
# core, per call, minimum over repetitions and over three alternating rounds. Installs Pinocchio
# from PyPI (`pin`, with `cmeel-eigen` and `cmeel-urdfdom-headers` for the headers) into
# bench/pinocchio/.venv and builds a small C++ timing program against it (header-only
# instantiation at -O3).
#
#   bench/pinocchio/run.sh [REPS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
reps=${1:-200}
build=$here/build
mkdir -p "$build"
venv=$here/.venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q pin cmeel-eigen cmeel-urdfdom-headers
prefix=$(echo "$venv"/lib/python3*/site-packages/cmeel.prefix)
if [ ! -x "$build/pin_bench" ] || [ "$here/pin_bench.cpp" -nt "$build/pin_bench" ]; then
  echo "building pin_bench (about two minutes)..."
  g++ -O3 -DNDEBUG -std=c++17 \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
    -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 \
    -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 \
    -I"$prefix/include" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom_headers" -I"$prefix/include/urdfdom" \
    "$here/pin_bench.cpp" -o "$build/pin_bench" \
    -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lpinocchio_default -lpinocchio_parsers -lurdfdom_model
fi
cd "$root"
cargo build --release -q -p neuromotor --bin neuromotor
cargo build --release -q -p neuromotor-robot --example time_dynamics
./target/release/neuromotor models export seven-dof --out "$build/seven-dof.urdf" 2>/dev/null
python3 - "$build/states.csv" <<'PY'
import random, sys
random.seed(7)
n = 7
with open(sys.argv[1], "w") as f:
    f.write(",".join([f"q{i}" for i in range(n)] + [f"qd{i}" for i in range(n)] + [f"qdd{i}" for i in range(n)]) + "\n")
    for _ in range(1000):
        f.write(",".join(repr(random.uniform(-1.5, 1.5)) for _ in range(3 * n)) + "\n")
PY
pin=(taskset -c 0)
command -v taskset >/dev/null || pin=()
# Three rounds, ours and Pinocchio alternating, each side's minimum over its rounds: a noisy
# phase of a shared machine then slows both sides, not whichever ran during it.
rm -f "$build"/ours-*.json "$build"/pinocchio-*.json
for round in 1 2 3; do
  "${pin[@]}" ./target/release/examples/time_dynamics "$build/seven-dof.urdf" "$build/states.csv" "$reps" > "$build/ours-$round.json"
  "${pin[@]}" "$build/pin_bench" "$build/seven-dof.urdf" "$build/states.csv" "$reps" > "$build/pinocchio-$round.json"
done
python3 "$here/compare.py" "$build/ours-*.json" "$build/pinocchio-*.json" \
  "$("$venv/bin/python" -c 'import pinocchio; print(pinocchio.__version__)')"
