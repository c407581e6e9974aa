#!/usr/bin/env bash
# neuromotor vs PyTorch: full-batch training of the inverse-dynamics MLP (`neuromotor fit
# --method mlp`: 32 × 32 tanh, Adam, float64) on every row of a log, both on one core, in one
# run. Installs PyTorch from PyPI into bench/pytorch/.venv (shared with run.sh).
#
#   bench/pytorch/fit.sh [LOG.csv] [ITERATIONS] [REPS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
log=${1:-$root/data/delan-character-2link.csv}
iterations=${2:-300}
reps=${3:-3}
venv=$here/.venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -c "import torch" 2>/dev/null || "$venv/bin/pip" install -q torch
cd "$root"
cargo build --release -q -p neuromotor-invdyn --example time_fit
pin=(taskset -c 0)
command -v taskset >/dev/null || pin=()
ours=$("${pin[@]}" ./target/release/examples/time_fit "$log" "$iterations" "$reps")
theirs=$("${pin[@]}" "$venv/bin/python" "$here/batch_fit.py" "$log" "$iterations" "$reps")
PYTHONPATH="$root/bench" python3 - "$ours" "$theirs" <<'PY'
import json, sys
from record import record
ours, theirs = json.loads(sys.argv[1]), json.loads(sys.argv[2])
ratio = theirs["iteration_ns"] / ours["iteration_ns"]
print(f"full-batch Adam iteration of a 32x32 tanh MLP on {ours['rows']} rows, float64, one core")
print(f"  neuromotor   : {ours['iteration_ns'] / 1e6:8.3f} ms   training nMSE after {ours['iterations']}: {ours['train_nmse']:.3e}")
print(f"  PyTorch {theirs['version']}: {theirs['iteration_ns'] / 1e6:8.3f} ms   training nMSE: {theirs['train_nmse']:.3e}")
print(f"  PyTorch / neuromotor = {ratio:.2f}x   (goal >= 1x: {'met' if ratio >= 1 else 'NOT met'})")
record(f"full-batch Adam iteration, 6-32-32-2 tanh MLP, {ours['rows']} rows, float64", ours["iteration_ns"] * 1e-9,
       f"PyTorch {theirs['version']} (CPU, 1 thread)", theirs["iteration_ns"] * 1e-9, ratio, "peer / ours", "≥ 1", ratio >= 1,
       f"training nMSE after {ours['iterations']}: {ours['train_nmse']:.1e} / {theirs['train_nmse']:.1e}")
PY
