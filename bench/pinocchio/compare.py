"""Reads the JSON lines of neuromotor's time_dynamics (the URDF loaded at run time; and, for a
real file, the same program with code generated for that arm attached) and of pin_bench for one
arm, checks the results agree, prints the timings side by side as ratios (ours / Pinocchio;
below 1 means we are faster) and records them.

    compare.py ARM OURS_GLOB GENERATED_GLOB PINOCCHIO_GLOB [VERSION [OUR_NAMES PEER_NAMES]]"""
import glob
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from record import record  # noqa: E402

# What each arm is, as a row names it.
ARMS = {
    "seven-dof": "built-in seven-dof arm (right-angle origins, code pre-built into the library: best case)",
    "xarm7": "xArm 7 URDF (serial, general origins)",
    "panda": "Panda + hand URDF (tree, prismatic fingers)",
    "ur5e_robotiq_2f85": "UR5e + Robotiq 2F-85 URDF (tree)",
}
# The goals on the real files: with code generated for the arm, and as loaded at run time.
GENERATED_GOALS = {"rnea": 0.35, "aba": 0.35, "crba": 0.5}
RUNTIME_GOALS = {"rnea": 0.5, "aba": 0.5, "crba": 0.7}


def load(pattern):
    """The timings of every file matching `pattern` (one per round), each key's minimum over
    the rounds; the results check of the first. (None, None) when nothing matches."""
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
    return timing, check


def in_our_order(check, perm):
    """Pinocchio's results on the first state, its joints put in our order (`perm[i]`: our
    joint i's index on Pinocchio's side; the mass matrix row-major)."""
    n = len(perm)
    m = check["mass"]
    return {"rnea": [check["rnea"][p] for p in perm], "aba": [check["aba"][p] for p in perm],
            "mass": [m[perm[i] * n + perm[j]] for i in range(n) for j in range(n)]}


def agree(name, ours_check, pin_check):
    for key in ("rnea", "aba", "mass"):
        diff = max(abs(a - b) for a, b in zip(ours_check[key], pin_check[key]))
        scale = max(abs(b) for b in pin_check[key])
        print(f"check {name} {key:5s}: max |ours - pinocchio| = {diff:.3e} (largest value {scale:.3e})")
        if len(ours_check[key]) != len(pin_check[key]) or diff > 1e-8 * max(1.0, scale):
            sys.exit(f"MISMATCH in {key} ({name})")


arm = sys.argv[1]
ours, ours_check = load(sys.argv[2])
gen, gen_check = load(sys.argv[3])
pin, pin_check = load(sys.argv[4])
version = f"Pinocchio {sys.argv[5]}".strip() if len(sys.argv) > 5 else "Pinocchio"
if ours is None or pin is None:
    sys.exit(f"no timings for {arm}")
# The joints by name: the two sides may number a tree's branches differently.
if len(sys.argv) > 7:
    ours_names = open(sys.argv[6]).read().split()
    pin_names = open(sys.argv[7]).read().split()
    pin_check = in_our_order(pin_check, [pin_names.index(n) for n in ours_names])
agree("as loaded", ours_check, pin_check)
if gen is not None:
    agree("generated", gen_check, pin_check)
    if not gen["generated"]:
        sys.exit(f"{arm}: the generated code was not attached")
label = ARMS.get(arm, arm)
dof = ours["dof"]
print(f"\n{label}, {dof} DOF, {ours['states']} states, per call, minimum over repetitions and rounds, one core")
print(f"{'algorithm':24s} {'neuromotor (ns)':>16s} {'pinocchio (ns)':>15s} {'ratio':>7s} {'goal':>7s}")
for algo in ("rnea", "aba", "crba"):
    b = pin[f"{algo}_ns"]
    if arm == "seven-dof":
        # The library's own arm: its constants match code shipped in the library, which
        # attaches itself — reported, not a goal (a user's URDF never gets it).
        a = ours[f"{algo}_ns"]
        what = "shipped generated code" if ours["generated"] else "specialised kernels"
        print(f"{algo + ' (' + what + ')':24s} {a:16.1f} {b:15.1f} {a / b:7.2f}")
        record(f"{algo.upper()}, {label}, {dof} DOF ({what})", a * 1e-9, version, b * 1e-9, a / b,
               "ours / peer", "— (best case)", None)
        continue
    # As a user's program runs it: the URDF loaded at run time, no generated code.
    a = ours[f"{algo}_ns"]
    goal = RUNTIME_GOALS[algo]
    print(f"{algo + ' (loaded at run time)':24s} {a:16.1f} {b:15.1f} {a / b:7.2f} {'<= ' + str(goal):>7s}  {'met' if a / b <= goal else 'NOT met'}")
    record(f"{algo.upper()}, {label}, {dof} DOF, loaded at run time", a * 1e-9, version, b * 1e-9, a / b,
           "ours / peer", f"≤ {goal}", a / b <= goal, "specialised kernels, what the CLI and Python run")
    if gen is not None:
        a = gen[f"{algo}_ns"]
        goal = GENERATED_GOALS[algo]
        print(f"{algo + ' (generated for it)':24s} {a:16.1f} {b:15.1f} {a / b:7.2f} {'<= ' + str(goal):>7s}  {'met' if a / b <= goal else 'NOT met'}")
        record(f"{algo.upper()}, {label}, {dof} DOF, code generated for it", a * 1e-9, version, b * 1e-9, a / b,
               "ours / peer", f"≤ {goal}", a / b <= goal, "models codegen --urdf FILE --crate DIR, attached at run time")
# The batched RNEA (all states in one call) as loaded, per state, beside Pinocchio's per-call
# RNEA (it has no batched call); reported, no goal of its own.
if arm != "seven-dof" and "rnea_batch_ns" in ours:
    a, b = ours["rnea_batch_ns"], pin["rnea_ns"]
    print(f"{'rnea batch':24s} {a:16.1f} {b:15.1f} {a / b:7.2f}   (per state, {ours['states']} states a call)")
    record(f"RNEA batched, {label}, {ours['states']} states a call (per state)", a * 1e-9,
           f"{version}, per call", b * 1e-9, a / b, "ours / peer", "— (throughput)", None)
