"""A robot's command input played by Cyclone DDS: reads ROS 2 Float64MultiArray commands on
rt/effort_controller/commands (reliable, XCDR1, as ros2_control's forward_command_controller
subscribes) and prints each one's data as a JSON line; exits after COUNT of them or 30 s.
Usage: take_commands.py DOMAIN COUNT."""
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros2_types import Float64MultiArray  # noqa: E402
from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

domain, count = int(sys.argv[1]), int(sys.argv[2])
dp = DomainParticipant(domain)
qos = Qos(
    Policy.Reliability.Reliable(duration(milliseconds=100)),
    Policy.History.KeepLast(10),
    Policy.DataRepresentation(use_cdrv0_representation=True),
)
reader = DataReader(dp, Topic(dp, "rt/effort_controller/commands", Float64MultiArray), qos=qos)
print("ready", flush=True)
seen, start = 0, time.time()
while seen < count and time.time() - start < 30:
    for m in reader.take(N=10):
        print(json.dumps(list(m.data)), flush=True)
        seen += 1
    time.sleep(0.005)
