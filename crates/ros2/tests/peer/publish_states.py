"""A robot played by Cyclone DDS: publishes ROS 2 JointStates (joints shuffled, one extra) on
rt/joint_states, best effort, XCDR1, for 20 s. Usage: publish_states.py DOMAIN."""
import os, sys, time
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros2_types import JointState, Header, Time
from cyclonedds.domain import DomainParticipant
from cyclonedds.topic import Topic
from cyclonedds.pub import DataWriter
from cyclonedds.core import Qos, Policy
from cyclonedds.util import duration
dp = DomainParticipant(int(sys.argv[1]))
qos = Qos(Policy.Reliability.BestEffort, Policy.DataRepresentation(use_cdrv0_representation=True))
t = Topic(dp, "rt/joint_states", JointState)
w = DataWriter(dp, t, qos=qos)
for k in range(400):
    w.write(JointState(header=Header(stamp=Time(sec=k, nanosec=5)), name=["extra", "b", "a"], position=[9.0, 2.0, 1.0], velocity=[0.0, 20.0, 10.0]))
    time.sleep(0.05)
