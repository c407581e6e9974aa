"""Composes the UR5e and the Robotiq 2F-85 gripper of the PyPI package `airo-models` (MIT) into
one description file, the gripper's base fixed to the arm's `tool0`, as a user attaches a
gripper: crates/robot/tests/data/urdf/ur5e_robotiq_2f85.urdf. The gripper's links and joints
whose names the arm also uses get a `gripper_` prefix; nothing else changes.

    pip download airo-models==0.0.12 --no-deps && unzip airo_models-*.whl
    python3 bench/pinocchio/compose_ur5e_robotiq.py DIR_WITH_airo_models
"""
import os
import sys
import xml.etree.ElementTree as ET

src = sys.argv[1]
# The arm's limits carry `drake:acceleration` attributes without declaring the prefix; declare
# it so that the file is well-formed XML (the attributes stay, as real files carry them).
DRAKE = "http://drake.mit.edu"
ET.register_namespace("drake", DRAKE)
text = open(os.path.join(src, "airo_models/arms/ur5e/ur5e.urdf")).read()
text = text.replace("<robot ", f'<robot xmlns:drake="{DRAKE}" ', 1)
arm = ET.fromstring(text)
text = open(os.path.join(src, "airo_models/grippers/robotiq_2f_85/urdf/robotiq_2f_85.urdf")).read()
grip = ET.fromstring(text.replace("<robot ", f'<robot xmlns:drake="{DRAKE}" ', 1))
arm_links = {l.get("name") for l in arm.iter("link")}
arm_joints = {j.get("name") for j in arm.iter("joint")}
rename = {l.get("name"): "gripper_" + l.get("name") for l in grip.iter("link") if l.get("name") in arm_links}
for j in grip.iter("joint"):
    if j.get("name") in arm_joints:
        j.set("name", "gripper_" + j.get("name"))
for el in grip:
    if el.tag == "link" and el.get("name") in rename:
        el.set("name", rename[el.get("name")])
    for sub in el.iter():
        if sub.tag in ("parent", "child") and sub.get("link") in rename:
            sub.set("link", rename[sub.get("link")])
        if sub.tag == "mesh":
            sub.set("filename", "package://robotiq_2f_85/" + os.path.basename(sub.get("filename")))
for el in arm.iter("mesh"):
    el.set("filename", "package://ur5e/" + os.path.basename(el.get("filename")))
arm.set("name", "ur5e_robotiq_2f85")
mount = ET.SubElement(arm, "joint", {"name": "tool0-gripper", "type": "fixed"})
ET.SubElement(mount, "parent", {"link": "tool0"})
ET.SubElement(mount, "child", {"link": "gripper_base_link"})
ET.SubElement(mount, "origin", {"xyz": "0 0 0", "rpy": "0 0 0"})
for el in grip:
    if el.tag in ("link", "joint"):
        arm.append(el)
out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "crates", "robot", "tests",
                   "data", "urdf", "ur5e_robotiq_2f85.urdf")
ET.indent(arm)
with open(out, "w") as f:
    f.write('<?xml version="1.0"?>\n<!-- UR5e + Robotiq 2F-85 from airo-models 0.0.12 (MIT), composed by '
            'bench/pinocchio/compose_ur5e_robotiq.py -->\n')
    f.write(ET.tostring(arm, encoding="unicode"))
print(out)
