#!/usr/bin/env bash
# Not a peer comparison: `neuromotor learn` with its defaults (300 s of on-line training at
# 250 Hz, the generic PID set-up, a 15-move held-out test) on the built-in seven-dof arm and
# on every shipped real description file, as a user runs it — plus the same files with their
# grippers held (`--lock`) and the Panda at 1 kHz. One Markdown row per run: the total test
# MSE's fall under PID + NN against PID alone, the joints PID + NN leaves worse, the guard.
# Issue 33's goal: on every joint no worse than PID, the total ≥ 80 % lower.
#
#   bench/learn/run.sh [--out FILE]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=
if [ "${1:-}" = --out ]; then out=$2; fi
cd "$root"
cargo build --release -q -p neuromotor
bin=$root/target/release/neuromotor
d=crates/robot/tests/data/urdf
robotiq=""
for j in finger_joint left_inner_knuckle_joint left_inner_finger_joint right_outer_knuckle_joint \
  right_inner_knuckle_joint right_inner_finger_joint; do robotiq="$robotiq --lock $j=0"; done
runs=(
  "--arm seven-dof"
  "--urdf $d/xarm7.urdf"
  "--urdf $d/z1.urdf"
  "--urdf $d/ur5_gripper.urdf --inertia balance"
  "--urdf $d/panda.urdf"
  "--urdf $d/panda.urdf --lock panda_finger_joint1=0.02 --lock panda_finger_joint2=0.02"
  "--urdf $d/panda.urdf --lock panda_finger_joint1=0.02 --lock panda_finger_joint2=0.02 --rate 1000"
  "--urdf $d/kinova.urdf"
  "--urdf $d/ur5e_robotiq_2f85.urdf"
  "--urdf $d/ur5e_robotiq_2f85.urdf$robotiq"
)
table=$(mktemp)
{
  echo "| \`neuromotor learn\` options | joints | PID + NN vs PID, total test MSE | joints worse than PID | goal met |"
  echo "|---|---|---|---|---|"
  for r in "${runs[@]}"; do
    # shellcheck disable=SC2086
    { "$bin" learn $r 2>&1 || true; } | awk -v opts="${r//$d\//}" '
      /^error/ { err = $0 }
      /joints\) on plant/ { n = $2; sub(/\(/, "", n) }
      /^[0-9]+,/ { split($0, f, ","); rows++; if (f[3] + 0 > f[2] + 0) worse = worse (worse == "" ? "" : ", ") f[1] }
      /^improvement/ { imp = $2 }
      /divergence guard/ { guard = "; the guard tripped" }
      END {
        if (err != "") { gsub(/\|/, "/", err); printf "| %s | — | %s | — | no |\n", opts, err; exit }
        met = (worse == "" && imp + 0 >= 80) ? "yes" : "no"
        fall = (imp + 0 >= 0) ? imp " % lower" : (-imp) " % higher"
        printf "| %s | %s | %s%s | %s | %s |\n", opts, rows, fall, guard, (worse == "" ? "none" : worse), met
      }'
  done
} >"$table"
cat "$table"
if [ -n "$out" ]; then
  { echo "Measured $(date -u +%F) on $(lscpu | sed -n 's/^Model name: *//p' | head -1), commit $(git rev-parse --short HEAD), by \`bench/learn/run.sh\`."; echo; cat "$table"; } >"$out.tmp"
  mv "$out.tmp" "$out"
fi
rm -f "$table"
