#!/usr/bin/env bash
# `neuromotor fit` on the real iCub arm data of ../shared/data/icub-arm-dynamics (not copied into
# the project): converts the whitespace-separated files (degrees) to one CSV with a header (rad),
# training file first, then fits on the training rows and reports nMSE on the test file's rows.
#
#   [ICUB_DATA=DIR] bench/icub/run.sh [FIT OPTIONS…]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
data=${ICUB_DATA:-$root/../shared/data/icub-arm-dynamics}
build=$here/build
mkdir -p "$build"
python3 - "$data" "$build/icub.csv" <<'PY'
import math, sys
src, out = sys.argv[1], sys.argv[2]
rows = []
for name in ("icubdyn_train.dat", "icubdyn_test.dat"):
    for line in open(f"{src}/{name}"):
        v = line.split()
        if len(v) != 18:
            continue
        x = [float(a) * math.pi / 180 for a in v[:12]]
        rows.append(x + [float(a) for a in v[12:]])
with open(out, "w") as f:
    f.write(",".join([f"q{i}" for i in range(1, 5)] + [f"qd{i}" for i in range(1, 5)] + [f"qdd{i}" for i in range(1, 5)] + [f"tau{i}" for i in range(1, 7)]) + "\n")
    for r in rows:
        f.write(",".join(repr(v) for v in r) + "\n")
PY
cd "$root"
cargo build --release -q -p neuromotor
# 2,000 training rows of 7,000: blocks:0.2857 trains on exactly the training file.
./target/release/neuromotor fit --data "$build/icub.csv" --split blocks:0.285714 --out "$build/icub-model.json" "$@" 2>&1 | grep -v "^$"
