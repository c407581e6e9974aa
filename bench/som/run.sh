#!/usr/bin/env bash
# neuromotor vs MiniSom (on-line: 60,000 updates of a 20×20 map on 4-D motion-map data) and vs
# somoclu (batch: 10 epochs of a 50×50 map), same data, initial weights and schedules, one core
# each (OMP_NUM_THREADS=1, rayon one thread). Installs the peers from PyPI into bench/som/.venv.
#
#   bench/som/run.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=$here/build
mkdir -p "$build"
venv=$here/.venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -c "import minisom, somoclu" 2>/dev/null || {
  "$venv/bin/pip" install -q numpy minisom setuptools wheel
  "$venv/bin/pip" install -q --no-build-isolation somoclu
}
cd "$root"
cargo build --release -q -p neuromotor-som --example peer_bench
export OMP_NUM_THREADS=1
pin=(taskset -c 0)
command -v taskset >/dev/null || pin=()
for mode in online batch; do
  ours=$("${pin[@]}" ./target/release/examples/peer_bench "$mode" "$build")
  peer=$("${pin[@]}" "$venv/bin/python" "$here/peers.py" "$mode" "$build")
  PYTHONPATH="$root/bench" python3 - "$ours" "$peer" <<'PY'
import json, sys
from record import record
ours, r = json.loads(sys.argv[1]), json.loads(sys.argv[2])
p = r["peer"]
ratio = p["seconds"] / ours["seconds"]
goal = 50 if r["mode"] == "online" else 20
print(f"{r['mode']}: neuromotor {ours['seconds'] * 1e3:.1f} ms, {p['lib']} {p['seconds'] * 1e3:.1f} ms CPU -> {ratio:.0f}x less CPU time (goal >= {goal}x: {'met' if ratio >= goal else 'NOT met'})")
print(f"  quantization error: neuromotor {r['ours']['qe']:.4f}, {p['lib']} {p['qe']:.4f}; "
      f"topographic error: neuromotor {r['ours']['te']:.4f}, {p['lib']} {p['te']:.4f}")
work = ("on-line SOM, 20 × 20, 60,000 updates (CPU time)" if r["mode"] == "online"
        else "batch SOM, 50 × 50, 10 epochs (CPU time)")
record(work, ours["seconds"], p["lib"], p["seconds"], ratio, "peer / ours", f"≥ {goal}", ratio >= goal,
       f"QE / TE {r['ours']['qe']:.4f} / {r['ours']['te']:.4f} vs {p['qe']:.4f} / {p['te']:.4f}")
PY
done
