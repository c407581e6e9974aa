"""A robot played by Eclipse Cyclone DDS (not our DDS): two pendulums with viscous and Coulomb
friction (the arm of tests/peer/pendulums.urdf, integrated here in 1 ms steps), publishing
ROS 2 JointStates on rt/joint_states (best effort, XCDR1; joints shuffled, an extra one) at
250 Hz and applying the latest Float64MultiArray from rt/effort_controller/commands (reliable).
Every 100th state is followed by a bad one (NaN, or a short position) that the node must refuse.
After SECONDS it goes quiet (the node's watchdog must stop the arm) and prints a JSON summary.
Usage: robot.py DOMAIN SECONDS [RATE_HZ]."""
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros2_types import Float64MultiArray, Header, JointState, Time  # noqa: E402
from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

domain, seconds = int(sys.argv[1]), float(sys.argv[2])
# Each pendulum: mass m (kg) at distance l (m) on a massless rod, about a horizontal axis;
# q = 0 horizontal, gravity pulling q positive (the URDF's y axis, the link along x).
M, L, G = [2.0, 1.0], [0.3, 0.25], 9.81
B, FC = [0.5, 0.3], [1.0, 0.5]  # viscous N·m·s/rad, Coulomb N·m (tanh-smoothed)
dp = DomainParticipant(domain)
rep = Policy.DataRepresentation(use_cdrv0_representation=True)
writer = DataWriter(dp, Topic(dp, "rt/joint_states", JointState), qos=Qos(Policy.Reliability.BestEffort, rep))
reader = DataReader(
    dp,
    Topic(dp, "rt/effort_controller/commands", Float64MultiArray),
    qos=Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.History.KeepLast(10), rep),
)
q, qd, tau = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
rate = float(sys.argv[3]) if len(sys.argv) > 3 else 250.0
commands, bad_commands, states, period = 0, 0, 0, 1.0 / rate
substeps = max(1, round(1000.0 / rate))
start = time.time()
while time.time() - start < seconds:
    for m in reader.take(N=20):
        if len(m.data) == 2 and all(math.isfinite(v) for v in m.data):
            tau = list(m.data)
            commands += 1
        else:
            bad_commands += 1
    for _ in range(substeps):  # 1 ms steps
        for j in range(2):
            inertia = M[j] * L[j] ** 2
            acc = (tau[j] + M[j] * G * L[j] * math.cos(q[j]) - B[j] * qd[j]
                   - FC[j] * math.tanh(qd[j] / 0.01)) / inertia
            qd[j] += acc * 1e-3
            q[j] += qd[j] * 1e-3
    t = time.time()
    stamp = Time(sec=int(t), nanosec=int((t - int(t)) * 1e9))
    writer.write(JointState(header=Header(stamp=stamp), name=["j2", "extra", "j1"],
                            position=[q[1], 0.0, q[0]], velocity=[qd[1], 0.0, qd[0]],
                            effort=[tau[1], 0.0, tau[0]]))
    states += 1
    if states % 100 == 0:
        bad = [q[1], 0.0, float("nan")] if states % 200 == 0 else [q[1], 0.0]
        writer.write(JointState(header=Header(stamp=stamp), name=["j2", "extra", "j1"],
                                position=bad, velocity=[qd[1], 0.0, qd[0]]))
    time.sleep(max(0.0, start + states * period - time.time()))
print(json.dumps({"states": states, "commands": commands, "bad_commands": bad_commands}), flush=True)
time.sleep(1.0)
