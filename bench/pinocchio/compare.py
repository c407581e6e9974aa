"""Reads the JSON lines of neuromotor's time_dynamics and pin_bench, checks the results agree,
prints the timings side by side as ratios (ours / Pinocchio; below 1 means we are faster)."""
import glob
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from record import record  # noqa: E402

def load(pattern):
    """The timings of every file matching `pattern` (one per round), each key's minimum over
    the rounds; the results check of the first."""
    timing, check = None, None
    for path in sorted(glob.glob(pattern)):
        rows = [json.loads(l) for l in open(path) if l.strip()]
        t = next(r for r in rows if "lib" in r)
        check = check or next(r for r in rows if "check" in r)
        if timing is None:
            timing = dict(t)
        else:
            for k, v in t.items():
                if k.endswith("_ns"):
                    timing[k] = min(timing[k], v)
    if timing is None:
        sys.exit(f"no timings match {pattern}")
    return timing, check

ours, ours_check = load(sys.argv[1])
version = sys.argv[3] if len(sys.argv) > 3 else ""
pin, pin_check = load(sys.argv[2])
for key in ("rnea", "aba", "mass"):
    diff = max(abs(a - b) for a, b in zip(ours_check[key], pin_check[key]))
    scale = max(abs(b) for b in pin_check[key])
    print(f"check {key:5s}: max |ours - pinocchio| = {diff:.3e} (largest value {scale:.3e})")
    if diff > 1e-8 * max(1.0, scale):
        print(f"MISMATCH in {key}", file=sys.stderr)
        sys.exit(1)
# The goals of the performance issue: the speed class of code-generated dynamics.
goals = {"rnea": 0.35, "aba": 0.35, "crba": 0.5}
print(f"\n{ours['dof']}-DOF arm, {ours['states']} states, per call, minimum over repetitions and rounds, one core")
print(f"{'algorithm':10s} {'neuromotor (ns)':>16s} {'pinocchio (ns)':>15s} {'ratio':>7s} {'goal':>6s}")
for algo, goal in goals.items():
    a, b = ours[f"{algo}_ns"], pin[f"{algo}_ns"]
    print(f"{algo:10s} {a:16.1f} {b:15.1f} {a / b:7.2f} {'<= ' + str(goal):>6s}  {'met' if a / b <= goal else 'NOT met'}")
    what = "generated code" if ours.get("generated") else "specialised kernels"
    record(f"{algo.upper()}, {ours['dof']}-DOF URDF, {ours['states']} states (per call, {what})", a * 1e-9,
           f"Pinocchio {version}".strip(), b * 1e-9, a / b, "ours / peer", f"≤ {goal}", a / b <= goal)
# The same URDF on the kernels specialised at load time, without generated code: what an arm
# of one's own runs until `neuromotor models codegen` has written code for it.
if ours.get("generated"):
    for algo in goals:
        a, b = ours[f"specialised_{algo}_ns"], pin[f"{algo}_ns"]
        print(f"{algo + ' spec.':10s} {a:16.1f} {b:15.1f} {a / b:7.2f}   (no generated code)")
        record(f"{algo.upper()}, same URDF, specialised kernels without generated code", a * 1e-9,
               f"Pinocchio {version}".strip(), b * 1e-9, a / b, "ours / peer", "— (reported)", None)
# The batched RNEA (all states in one call): throughput per state,
# beside Pinocchio's per-call RNEA (it has no batched call); reported, no goal of its own.
if "rnea_batch_ns" in ours:
    a, b = ours["rnea_batch_ns"], pin["rnea_ns"]
    print(f"{'rnea batch':10s} {a:16.1f} {b:15.1f} {a / b:7.2f}   (per state, {ours['states']} states a call)")
    record(f"RNEA batched, {ours['dof']}-DOF URDF, {ours['states']} states a call (per state)", a * 1e-9,
           f"Pinocchio {version}, per call".strip(), b * 1e-9, a / b, "ours / peer", "— (throughput)", None)
