"""Writes a rosbag2 of /joint_states with the PyPI `rosbags` package (not ours): irregular
stamps, joints shuffled with an extra one, and a gap; storage mcap or sqlite3.
Usage: write_bag.py OUT_DIR mcap|sqlite3 ROWS. Also writes OUT_DIR.csv with the same rows in
the arm's order (a, b), the time axis from the stamps."""
import math
import random
import sys
from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

out, storage, rows = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3])
ts = get_typestore(Stores.ROS2_JAZZY)
JointState = ts.types["sensor_msgs/msg/JointState"]
Header = ts.types["std_msgs/msg/Header"]
Time = ts.types["builtin_interfaces/msg/Time"]
plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
rng = random.Random(5)
t = 0.0
lines = ["t,q_a,q_b,qd_a,qd_b,tau_a,tau_b"]
with Writer(out, version=9, storage_plugin=plugin) as w:
    c = w.add_connection("/joint_states", JointState.__msgtype__, typestore=ts)
    for k in range(rows):
        t += 0.004 + rng.uniform(-0.001, 0.001) + (0.5 if k == rows // 2 else 0.0)
        qa, qb = math.sin(t), math.cos(0.7 * t)
        va, vb = math.cos(t), -0.7 * math.sin(0.7 * t)
        ea, eb = 2.0 * qa + qb * qb, 0.3 * qa - qb
        import numpy as np

        msg = JointState(
            header=Header(stamp=Time(sec=int(t), nanosec=int(round((t - int(t)) * 1e9))), frame_id=""),
            name=["b", "gripper", "a"],
            position=np.array([qb, 0.01, qa]),
            velocity=np.array([vb, 0.0, va]),
            effort=np.array([eb, 0.0, ea]),
        )
        w.write(c, int(t * 1e9), ts.serialize_cdr(msg, JointState.__msgtype__))
        stamp = int(t) + int(round((t - int(t)) * 1e9)) * 1e-9
        lines.append(f"{stamp!r},{qa!r},{qb!r},{va!r},{vb!r},{ea!r},{eb!r}")
Path(str(out) + ".csv").write_text("\n".join(lines) + "\n")
