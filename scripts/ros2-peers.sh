#!/usr/bin/env bash
# The independent peers of the ROS 2 tests, from PyPI only: Eclipse Cyclone DDS's Python
# binding (the DDS inside ROS 2's rmw_cyclonedds_cpp) to play a robot, and `rosbags` to write
# rosbag2 files in both storages. Installs them into a virtual environment in
# target/ros2-peers/ and prints the variables that switch the tests on:
#
#   eval "$(scripts/ros2-peers.sh)"
#   cargo test --workspace
#
# Every test keeps its DDS traffic on loopback (tests/peer/cyclone-loopback.xml for Cyclone).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/target/ros2-peers"
if ! "$venv/bin/python" -c "import cyclonedds, rosbags" >/dev/null 2>&1; then
  python3 -m venv "$venv" >&2
  "$venv/bin/pip" install -q "cyclonedds==11.0.1" "rosbags==0.11.9" "numpy<3" >&2
fi
echo "export NEUROMOTOR_CYCLONE_PEER='$venv/bin/python'"
echo "export NEUROMOTOR_ROSBAGS_PYTHON='$venv/bin/python'"
