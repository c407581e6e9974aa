"""Pinocchio truth tables for the real arms in crates/robot/tests/data/urdf.

For each file (and for the Panda and the UR5e with their fingers locked, Pinocchio's reduced
model), 12 seeded
random states: joint positions within the limits (±π where unbounded), velocities and
accelerations in ±2, torques in ±5; Pinocchio's RNEA, CRBA (symmetrised) and ABA at each, with
gravity (0, 0, −9.81). Written as JSON beside the files; the robot crate's tests compare ours to
them (tests/real_arms.rs).

    bench/pinocchio/truth.sh        # installs `pin` from PyPI into a venv and runs this
"""
import json
import os
import sys

import numpy as np
import pinocchio as pin

here = os.path.dirname(os.path.abspath(__file__))
data = os.path.join(here, "..", "..", "crates", "robot", "tests", "data")
CASES = [
    ("panda.urdf", []),
    ("panda.urdf", [("panda_finger_joint1", 0.01), ("panda_finger_joint2", 0.02)]),
    ("ur5_gripper.urdf", []),
    ("ur5e_robotiq_2f85.urdf", []),
    ("ur5e_robotiq_2f85.urdf", [(j, 0.0) for j in (
        "finger_joint", "left_inner_finger_joint", "left_inner_knuckle_joint",
        "right_outer_knuckle_joint", "right_inner_finger_joint", "right_inner_knuckle_joint")]),
    ("kinova.urdf", []),
    ("xarm7.urdf", []),
    ("z1.urdf", []),
]


def theta_to_q(model, theta):
    q = np.zeros(model.nq)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        t = theta[jm.idx_v]
        if jm.nq == 2:  # unbounded revolute: (cos, sin)
            q[jm.idx_q], q[jm.idx_q + 1] = np.cos(t), np.sin(t)
        else:
            q[jm.idx_q] = t
    return q


def main():
    out_dir = os.path.join(data, "pinocchio")
    os.makedirs(out_dir, exist_ok=True)
    for file, lock in CASES:
        full = pin.buildModelFromUrdf(os.path.join(data, "urdf", file))
        model = full
        if lock:
            ids = [full.getJointId(n) for n in [n for n, _ in lock]]
            q0 = pin.neutral(full)
            for (n, v), jid in zip(lock, ids):
                q0[full.joints[jid].idx_q] = v
            model = pin.buildReducedModel(full, ids, q0)
        d = model.createData()
        rng = np.random.default_rng(42)
        names = [model.names[j] for j in range(1, model.njoints)]
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        states = []
        for _ in range(12):
            theta = np.zeros(model.nv)
            for j in range(1, model.njoints):
                jm = model.joints[j]
                if jm.nq == 2:
                    theta[jm.idx_v] = rng.uniform(-np.pi, np.pi)
                else:
                    a, b = lo[jm.idx_q], hi[jm.idx_q]
                    a, b = max(a, -np.pi), min(b, np.pi)
                    theta[jm.idx_v] = rng.uniform(a, b)
            qd = rng.uniform(-2, 2, model.nv)
            qdd = rng.uniform(-2, 2, model.nv)
            tau_in = rng.uniform(-5, 5, model.nv)
            q = theta_to_q(model, theta)
            tau = pin.rnea(model, d, q, qd, qdd).copy()
            m = pin.crba(model, d, q).copy()
            m = np.triu(m) + np.triu(m, 1).T
            acc = pin.aba(model, d, q, qd, tau_in).copy()
            states.append({
                "q": theta.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(), "tau_in": tau_in.tolist(),
                "rnea": tau.tolist(), "mass": m.flatten().tolist(), "aba": acc.tolist(),
            })
        name = file.replace(".urdf", "") + ("_locked" if lock else "")
        with open(os.path.join(out_dir, name + ".json"), "w") as f:
            json.dump({"file": file, "lock": lock, "pinocchio": pin.__version__, "joints": names,
                       "states": states}, f)
        print(f"{name}: {model.nv} joints")


if __name__ == "__main__":
    sys.exit(main())
