#!/usr/bin/env bash
# Every peer comparison of bench/ side by side, then the criterion benches, gathered into one
# table: work, ours, peer, ratio, goal, met / not met — written as CSV, JSON and Markdown
# (bench/results/report.md, from which `neuromotor readme` fills the README's performance
# tables) with the machine and date.
#
#   bench/all.sh [--quick] [--out DIR]
#
# --quick: fewer repetitions and shorter criterion runs (a few minutes once the peers are
# installed; the numbers are noisier). Each script installs its peer from PyPI the first time.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
quick=0
out=$here/results
while [ $# -gt 0 ]; do
  case $1 in
    --quick) quick=1 ;;
    --out) out=$2; shift ;;
    *) echo "usage: bench/all.sh [--quick] [--out DIR]" >&2; exit 2 ;;
  esac
  shift
done
mkdir -p "$out"
out=$(cd "$out" && pwd)
export BENCH_ROWS=$out/rows.jsonl
: >"$BENCH_ROWS"
if [ $quick = 1 ]; then
  pin_reps=30 updates=2000 online_reps=2 fit_iters=50 fit_reps=1 gp_rows=300
  crit=(--warm-up-time 0.5 --measurement-time 1)
else
  pin_reps=300 updates=20000 online_reps=5 fit_iters=300 fit_reps=3 gp_rows=1000
  crit=()
fi
start=$(date +%s)
step() { echo; echo "== $* =="; }
step "Pinocchio: RNEA, ABA, CRBA"
"$here/pinocchio/run.sh" "$pin_reps"
step "PyTorch: on-line update"
"$here/pytorch/run.sh" "$updates" "$online_reps"
step "PyTorch: full-batch MLP training"
"$here/pytorch/fit.sh" "$root/data/delan-character-2link.csv" "$fit_iters" "$fit_reps"
step "MiniSom and somoclu"
"$here/som/run.sh"
step "Python: batched RNEA against a loop over Pinocchio's bindings"
"$here/python/run.sh" "$( [ $quick = 1 ] && echo 20000 || echo 100000 )" "$( [ $quick = 1 ] && echo 1 || echo 3 )"
step "scikit-learn: Gaussian process"
ROWS=$gp_rows "$here/sklearn/gp.sh"
step "reproduce, every experiment"
cd "$root"
cargo build --release -q -p neuromotor
# The data sets the project does not ship (the iCub logs) from ../shared/data when it is there,
# as the records before the default data folder became the project's own data/ alone.
NEUROMOTOR_DATA="${NEUROMOTOR_DATA:-data:../shared/data}" \
  /usr/bin/time -f "%e %M" -o "$out/reproduce.time" ./target/release/neuromotor reproduce --out "$out/report-run" --quiet
read -r secs kib <"$out/reproduce.time"
# The loop-tick row's accuracy is the report's measurement (newton-xu: ImexEuler against fine RK4).
python3 -c 'import json, sys; i = json.load(open(sys.argv[1])).get("imex") or {}; json.dump({"imex": {k: v for k, v in i.items() if k != "run"}}, open(sys.argv[2], "w"))' \
  "$out/report-run/newton-xu/results.json" "$out/newton-xu-imex.json"
rm -rf "$out/report-run" "$out/reproduce.time"
PYTHONPATH="$here" python3 -c "from record import record; record('reproduce, every experiment, $(nproc) cores', $secs, 'target 60 s', 60.0, $secs / 60.0, 'ours / target', '≤ 1', $secs <= 60, 'peak memory $((kib / 1024)) MiB')"
step "criterion benches"
cd "$root"
for b in neuromotor-robot:dynamics neuromotor-nn:network neuromotor-som:som neuromotor-control:control neuromotor-invdyn:invdyn; do
  taskset -c 0 true 2>/dev/null && pin=(taskset -c 0) || pin=()
  "${pin[@]}" cargo bench -q -p "${b%%:*}" --bench "${b##*:}" -- --noplot "${crit[@]}" >/dev/null
done
python3 "$here/collect.py" "$out" "$root/target/criterion" "$start" "$quick"
