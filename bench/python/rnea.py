"""RNEA on N states from Python: neuromotor's one batched call against a Python loop over
Pinocchio's `rnea`, on the description files users bring (the shipped xArm 7, Panda with its
hand, UR5e + Robotiq 2F-85: each loaded at run time by both), same states; results checked
equal; wall time, minimum over repetitions. neuromotor is timed on every core (its rows are
shared out over threads) and, for the per-core figure, with RAYON_NUM_THREADS=1 in a child
process.

    rnea.py [STATES] [REPS]"""
import os
import subprocess
import sys
import time

import numpy as np
import pinocchio as pin

import neuromotor as nm

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from record import record  # noqa: E402

n_states = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
reps = int(sys.argv[2]) if len(sys.argv) > 2 else 3

if os.environ.get("NEUROMOTOR_CHILD"):
    urdf = os.environ["NEUROMOTOR_CHILD"]
    arm = nm.Arm.from_urdf(urdf)
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.uniform(-1.5, 1.5, (n_states, arm.dof)) for _ in range(3))
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        arm.rnea(q, qd, qdd)
        best = min(best, time.perf_counter() - t0)
    print(best)
    sys.exit(0)

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
ARMS = [
    ("xarm7", "xArm 7"),
    ("panda", "Panda + hand, a tree"),
    ("ur5e_robotiq_2f85", "UR5e + Robotiq 2F-85, a tree"),
]
cores = os.cpu_count()
for file, label in ARMS:
    urdf = os.path.join(ROOT, "crates", "robot", "tests", "data", "urdf", file + ".urdf")
    arm = nm.Arm.from_urdf(urdf)
    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    assert model.nv == arm.dof, (model.nv, arm.dof)
    # The joints by name: the two number a tree's branches differently (every joint here has
    # one coordinate). perm[i]: Pinocchio's index of our joint i.
    pin_names = list(model.names)[1:]
    perm = [pin_names.index(n) for n in arm.joint_names]
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.uniform(-1.5, 1.5, (n_states, arm.dof)) for _ in range(3))
    inv = np.argsort(perm)
    pq, pqd, pqdd = q[:, inv], qd[:, inv], qdd[:, inv]

    def ours():
        return arm.rnea(q, qd, qdd)

    def peer():
        out = np.empty_like(q)
        for i in range(n_states):
            out[i] = pin.rnea(model, data, pq[i], pqd[i], pqdd[i])
        return out[:, perm]

    def timed(f):
        best, result = float("inf"), None
        for _ in range(reps):
            t0 = time.perf_counter()
            result = f()
            best = min(best, time.perf_counter() - t0)
        return best, result

    t_ours, tau_ours = timed(ours)
    t_peer, tau_peer = timed(peer)
    diff = float(np.max(np.abs(tau_ours - tau_peer)))
    scale = float(np.max(np.abs(tau_peer)))
    print(f"{label}: check max |ours − pinocchio| = {diff:.3e} (largest torque {scale:.3e})")
    if diff > 1e-8 * max(1.0, scale):
        sys.exit("MISMATCH")
    env = dict(os.environ, NEUROMOTOR_CHILD=urdf, RAYON_NUM_THREADS="1")
    t_one = float(subprocess.check_output([sys.executable, __file__, str(n_states), str(reps)], env=env))
    n = arm.dof
    print(f"RNEA on {n_states} states of {label} ({n} DOF) from Python (minimum of {reps}):")
    print(f"  neuromotor, one batched call, {cores} threads: {t_ours:.4f} s ({1e9 * t_ours / n_states:.0f} ns/state)")
    print(f"  neuromotor, one batched call, 1 thread:      {t_one:.4f} s ({1e9 * t_one / n_states:.0f} ns/state)")
    print(f"  Pinocchio {pin.__version__}, Python loop:          {t_peer:.4f} s ({1e9 * t_peer / n_states:.0f} ns/state)")
    ratio, ratio_one = t_peer / t_ours, t_peer / t_one
    print(f"  speed-up {ratio:.1f}× ({ratio_one:.1f}× on one thread); goal ≥ 10×: {'met' if ratio >= 10 else 'NOT met'}")
    note = "URDF loaded at run time by both"
    record(f"RNEA from Python, {n_states} states, {label}, {n} DOF ({cores} threads)", t_ours,
           f"Pinocchio {pin.__version__}, Python loop", t_peer, ratio, "peer / ours", "≥ 10", ratio >= 10, note)
    record(f"RNEA from Python, {n_states} states, {label}, {n} DOF (1 thread)", t_one,
           f"Pinocchio {pin.__version__}, Python loop", t_peer, ratio_one, "peer / ours", "≥ 10", ratio_one >= 10, note)
