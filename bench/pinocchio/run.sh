#!/usr/bin/env bash
# neuromotor vs Pinocchio: RNEA, ABA and CRBA, per call, on the description files users bring —
# the shipped xArm 7 (a serial arm at its real, general angles), Panda with its hand (a tree
# with two prismatic fingers) and UR5e + Robotiq 2F-85 (a tree of twelve joints) — and, as a
# row labelled so, on the built-in 7-DOF arm (right-angle origins, its generated code pre-built
# into the library: our best case). For each real file, ours twice:
#   - as a user runs it: the URDF loaded at run time (the kernels specialised at load time;
#     what the CLI and Python run), and
#   - with code generated for that arm: `neuromotor models codegen --urdf FILE --crate DIR`,
#     built into the same timing program, which attaches it to the URDF loaded at run time.
# Same states for both sides (1,000, uniform in the joints' limits clipped to ±1.5), both
# checked to give the same numbers first; minimum over repetitions and over three alternating
# rounds, one core. Installs Pinocchio from PyPI (`pin`, with `cmeel-eigen` and
# `cmeel-urdfdom-headers` for the headers) into bench/pinocchio/.venv and builds a small C++
# timing program against it (header-only instantiation at -O3).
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
  echo "building pin_bench (about three minutes)..."
  g++ -O3 -DNDEBUG -std=c++17 \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
    -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 \
    -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 \
    -I"$prefix/include" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom_headers" -I"$prefix/include/urdfdom" \
    "$here/pin_bench.cpp" -o "$build/pin_bench" \
    -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lpinocchio_default -lpinocchio_parsers -lurdfdom_model
fi
version=$("$venv/bin/python" -c 'import pinocchio; print(pinocchio.__version__)')
cd "$root"
cargo build --release -q -p neuromotor --bin neuromotor
cargo build --release -q -p neuromotor-robot --example time_dynamics
./target/release/neuromotor models export seven-dof --out "$build/seven-dof.urdf" 2>/dev/null
urdfs=crates/robot/tests/data/urdf
pin=(taskset -c 0)
command -v taskset >/dev/null || pin=()

# The states of arm $1 into $2 (our joint order) and $3 (Pinocchio's), the same physical states:
# a header row, then q, q̇, q̈ of every moving joint, q within the joint's limits clipped to
# ±1.5. Each side's joint names, in its order, are kept beside them for compare.py.
states() {
  ./target/release/examples/time_dynamics "$1" --names >"$2.names"
  "$venv/bin/python" -c 'import pinocchio as pin, sys; print("\n".join(pin.buildModelFromUrdf(sys.argv[1]).names[1:]))' "$1" >"$3.names"
  python3 - "$1" "$2" "$3" <<'PY'
import random, sys
import xml.etree.ElementTree as ET
robot = ET.parse(sys.argv[1]).getroot()
joints = {j.get("name"): j for j in robot.findall("joint")}
ours = open(sys.argv[2] + ".names").read().split()
peer = open(sys.argv[3] + ".names").read().split()
if sorted(ours) != sorted(peer):
    sys.exit(f"the joints differ: {ours} vs {peer}")
def rng(name):
    j = joints[name]
    lim = j.find("limit")
    if j.get("type") == "continuous" or lim is None:
        return -1.5, 1.5
    return max(float(lim.get("lower", "-1.5")), -1.5), min(float(lim.get("upper", "1.5")), 1.5)
random.seed(7)
rows = []
for _ in range(1000):
    rows.append({n: (random.uniform(*rng(n)), random.uniform(-1.5, 1.5), random.uniform(-1.5, 1.5)) for n in ours})
n = len(ours)
for path, order in ((sys.argv[2], ours), (sys.argv[3], peer)):
    with open(path, "w") as f:
        f.write(",".join([f"q{i}" for i in range(n)] + [f"qd{i}" for i in range(n)] + [f"qdd{i}" for i in range(n)]) + "\n")
        for r in rows:
            f.write(",".join(repr(r[name][k]) for k in range(3) for name in order) + "\n")
PY
}

# A timing program with code generated for the arm in $1 (name $2): the crate that
# `models codegen --crate` writes, and time_dynamics built against it (one target directory,
# this workspace's lock file).
generated() {
  local gen=$build/gen-$2 harness=$build/harness-$2
  rm -rf "$gen"
  ./target/release/neuromotor models codegen --urdf "$1" --crate "$gen" --name "gen-$2" </dev/null >&2 2>/dev/null
  mkdir -p "$harness/src"
  cat >"$harness/Cargo.toml" <<TOML
[package]
name = "harness-$2"
version = "0.1.0"
edition = "2021"
publish = false

[dependencies]
neuromotor-robot = { path = "$root/crates/robot" }
gen = { path = "$gen", package = "gen-$2" }

# Its own workspace (it lives under this one's directory, but is no member of it).
[workspace]
TOML
  cat >"$harness/src/main.rs" <<RS
//! The time_dynamics example with the code generated for '$2' attached.
#[allow(dead_code)]
#[path = "$root/crates/robot/examples/time_dynamics.rs"]
mod timing;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    timing::run(|chain| Ok(gen::attach(chain)?))
}
RS
  cp Cargo.lock "$harness/Cargo.lock"
  CARGO_TARGET_DIR=$build/target cargo build --release -q --offline --manifest-path "$harness/Cargo.toml" </dev/null >&2
  echo "$build/target/release/harness-$2"
}

rm -f "$build"/ours-*.json "$build"/gen-*.json "$build"/pinocchio-*.json
for arm in seven-dof xarm7 panda ur5e_robotiq_2f85; do
  if [ $arm = seven-dof ]; then urdf=$build/seven-dof.urdf; else urdf=$urdfs/$arm.urdf; fi
  states "$urdf" "$build/states-$arm.csv" "$build/states-$arm-pin.csv"
  harness=""
  if [ $arm != seven-dof ]; then
    echo "generating and building code for $arm..."
    harness=$(generated "$urdf" "$arm")
  fi
  # Three rounds, the sides alternating, each side's minimum over its rounds: a noisy phase of
  # a shared machine then slows every side, not whichever ran during it.
  for round in 1 2 3; do
    "${pin[@]}" ./target/release/examples/time_dynamics "$urdf" "$build/states-$arm.csv" "$reps" > "$build/ours-$arm-$round.json"
    if [ -n "$harness" ]; then
      "${pin[@]}" "$harness" "$urdf" "$build/states-$arm.csv" "$reps" > "$build/gen-$arm-$round.json"
    fi
    "${pin[@]}" "$build/pin_bench" "$urdf" "$build/states-$arm-pin.csv" "$reps" > "$build/pinocchio-$arm-$round.json"
  done
  python3 "$here/compare.py" "$arm" "$build/ours-$arm-*.json" "$build/gen-$arm-*.json" "$build/pinocchio-$arm-*.json" "$version" \
    "$build/states-$arm.csv.names" "$build/states-$arm-pin.csv.names"
done
