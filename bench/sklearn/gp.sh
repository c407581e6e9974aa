#!/usr/bin/env bash
# neuromotor's Gaussian process (`fit --method gp`) against scikit-learn's
# GaussianProcessRegressor on the same log and split, both on one core, in one run: fitting
# time (hyper-parameters included) and held-out nMSE per output. Installs scikit-learn from
# PyPI into bench/sklearn/.venv.
#
#   [ROWS=N] bench/sklearn/gp.sh [LOG.csv] [TRAIN_FRACTION]
# Default log: the simulated 7-joint arm (the inverse-dynamics experiment's third data set,
# written by the seven_dof_log example), its first ROWS rows (default 1,000; scikit-learn's
# gradient takes O(rows² × inputs) memory and time per output, so all 3,000 rows take it
# about an hour on one core), first 70 % training.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=$here/build
mkdir -p "$build"
frac=${2:-0.7}
cd "$root"
cargo build --release -q -p neuromotor -p neuromotor-experiments --example seven_dof_log
rows=${ROWS:-1000}
if [ $# -ge 1 ]; then
  log=$1
else
  [ -f "$build/seven_dof.csv" ] || ./target/release/examples/seven_dof_log "$build/seven_dof.csv"
  log=$build/seven_dof_$rows.csv
  head -n $((rows + 1)) "$build/seven_dof.csv" >"$log"
fi
venv=$here/.venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -c "import sklearn" 2>/dev/null || "$venv/bin/pip" install -q scikit-learn
pin=(taskset -c 0)
command -v taskset >/dev/null || pin=()
# Ours twice: as `fit` runs by default (hyper-parameters on at most 500 rows, 60 L-BFGS
# iterations), and with the work scikit-learn does (hyper-parameters on every training row,
# L-BFGS until it stops, up to 1,000 iterations): both rows are recorded, each saying so.
RAYON_NUM_THREADS=1 "${pin[@]}" ./target/release/neuromotor fit --data "$log" --split "blocks:$frac" \
  --method gp --out "$build/gp-model.json" >"$build/ours.txt" 2>&1
RAYON_NUM_THREADS=1 "${pin[@]}" ./target/release/neuromotor fit --data "$log" --split "blocks:$frac" \
  --method gp --gp-optimize-rows 1000000 --gp-iterations 1000 --out "$build/gp-model-full.json" \
  >"$build/ours-full.txt" 2>&1
theirs=$(PYTHONWARNINGS=ignore OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "${pin[@]}" "$venv/bin/python" "$here/gp.py" "$log" "$frac")
PYTHONPATH="$root/bench" python3 - "$build/gp-model.comparison.csv" "$build/gp-model-full.comparison.csv" "$theirs" <<'PY'
import csv, json, sys
from record import record
theirs = json.loads(sys.argv[3])
k = len(theirs["nmse"])
tn = sum(theirs["nmse"]) / k
print(f"Gaussian process, ARD squared exponential, {theirs['train_rows']} training rows, {k} outputs, one core")
print(f"  scikit-learn {theirs['version']}: {theirs['seconds']:8.2f} s   held-out nMSE mean {tn:.4f}  {' '.join(f'{v:.4f}' for v in theirs['nmse'])}")
peer = (f"scikit-learn {theirs['version']}: hyper-parameters on all {theirs['train_rows']} rows, "
        f"L-BFGS-B to convergence, one start")
for path, what in ((sys.argv[1], "fit's defaults: hyper-parameters on ≤ 500 rows, 60 L-BFGS iterations"),
                   (sys.argv[2], "the peer's work: hyper-parameters on every training row, L-BFGS to its stop (≤ 1,000)")):
    ours = {r["method"]: r for r in csv.DictReader(open(path))}["gp"]
    on = [float(ours[f"nmse_{i}"]) for i in range(1, k + 1)]
    print(f"  neuromotor ({what}): {float(ours['fit_s']):8.2f} s   held-out nMSE mean {sum(on)/k:.4f}")
    ratio = theirs["seconds"] / float(ours["fit_s"])
    acc = sum(on) / k <= tn
    print(f"    scikit-learn / neuromotor time = {ratio:.1f}x (goal >= 5x: {'met' if ratio >= 5 else 'NOT met'}); "
          f"as accurate (mean nMSE): {'yes' if acc else 'no'}")
    record(f"GP fit with hyper-parameters, ARD SE, {theirs['train_rows']} rows × {k} outputs — ours: {what}",
           float(ours["fit_s"]), peer, theirs["seconds"], ratio, "peer / ours", "≥ 5, as accurate", ratio >= 5 and acc,
           f"held-out nMSE mean {sum(on)/k:.4f} vs {tn:.4f}")
PY
