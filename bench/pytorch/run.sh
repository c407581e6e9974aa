#!/usr/bin/env bash
# neuromotor vs PyTorch: one on-line update (forward + backward + SGD step, one sample) of the
# Newton–Xu per-joint network, both on one core, in one run. Installs PyTorch from PyPI into
# bench/pytorch/.venv (the PyPI wheel brings CUDA libraries; only the CPU is used).
#
#   bench/pytorch/run.sh [UPDATES] [REPS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
updates=${1:-20000}
reps=${2:-5}
venv=$here/.venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -c "import torch" 2>/dev/null || "$venv/bin/pip" install -q torch
cd "$root"
cargo build --release -q -p neuromotor-nn --example time_online
pin=(taskset -c 0)
command -v taskset >/dev/null || pin=()
ours=$("${pin[@]}" ./target/release/examples/time_online "$updates" "$((reps * 4))")
theirs=$("${pin[@]}" "$venv/bin/python" "$here/online_update.py" "$updates" "$reps")
PYTHONPATH="$root/bench" python3 - "$ours" "$theirs" <<'PY'
import json, sys
from record import record
ours, theirs = json.loads(sys.argv[1]), json.loads(sys.argv[2])
ratio = theirs["update_ns"] / ours["update_ns"]
floor = ours["plain_ns"] / ours["update_ns"]
print("on-line update of a 5-13-20-1 tanh network, one sample, float64, one core")
print(f"  neuromotor, fused plan : {ours['update_ns']:9.1f} ns  (kernel: {ours['kernel']}; others: {ours['other_kernels_ns']})")
print(f"  neuromotor, engine     : {ours['engine_ns']:9.1f} ns")
print(f"  plain hand-written loop: {ours['plain_ns']:9.1f} ns  (bench/floor/plain_update.rs)")
print(f"  PyTorch {theirs['version']}: {theirs['update_ns']:9.1f} ns")
print(f"  PyTorch / neuromotor = {ratio:.0f}x   (goal >= 50x: {'met' if ratio >= 50 else 'NOT met'})")
print(f"  plain loop / fused plan = {floor:.2f}x   (goal >= 3x: {'met' if floor >= 3 else 'NOT met'})")
print(f"  {ours['flops']:.0f} flop per update; at the measured scalar rate of {ours['scalar_flops_per_s'] / 1e9:.2f} Gflop/s "
      f"that is {ours['ideal_ns']:.0f} ns, so neuromotor runs at {ours['ratio_to_ideal']:.2f}x that")
work = "on-line update, 5-13-20-1 tanh network, one sample, float64"
others = ", ".join(f"{k} {v:.0f} ns" for k, v in ours["other_kernels_ns"].items())
note = f"fused plan ({ours['kernel']}; {others}); the general engine {ours['engine_ns']:.0f} ns"
record(work, ours["update_ns"] * 1e-9, f"PyTorch {theirs['version']} (CPU, 1 thread)", theirs["update_ns"] * 1e-9,
       ratio, "peer / ours", "≥ 50", ratio >= 50, note)
record(work, ours["update_ns"] * 1e-9, "target 0.3 µs", 0.3e-6, ours["update_ns"] * 1e-9 / 0.3e-6, "ours / target", "≤ 1",
       ours["update_ns"] <= 300, note)
record(work, ours["update_ns"] * 1e-9, "plain hand-written Rust loop (bench/floor)", ours["plain_ns"] * 1e-9, floor,
       "peer / ours", "≥ 3", floor >= 3, note)
record(work, ours["update_ns"] * 1e-9, f"scalar arithmetic floor ({ours['flops']:.0f} flop at {ours['scalar_flops_per_s'] / 1e9:.1f} Gflop/s)",
       ours["ideal_ns"] * 1e-9, ours["ratio_to_ideal"], "ours / peer", "≤ 3", ours["ratio_to_ideal"] <= 3)
PY
