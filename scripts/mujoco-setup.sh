#!/usr/bin/env bash
# MuJoCo for the `mujoco` feature of neuromotor-robot, from the package registries only: the
# PyPI wheel mujoco==3.17.0 carries libmujoco.so.3.17.0, which mujoco-rs 7.0.0 (wrapping
# MuJoCo 3.17.0) links through MUJOCO_DYNAMIC_LINK_DIR. Downloads the wheel with pip, extracts
# the library into target/mujoco/lib/ (with the libmujoco.so name the linker wants) and prints
# the two variables to export:
#
#   eval "$(scripts/mujoco-setup.sh)"
#   cargo test -p neuromotor-robot --features mujoco --test mujoco
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
lib="$root/target/mujoco/lib"
if [ ! -e "$lib/libmujoco.so.3.17.0" ]; then
  mkdir -p "$root/target/mujoco/wheel" "$lib"
  python3 -m pip download -q --no-deps "mujoco==3.17.0" -d "$root/target/mujoco/wheel" >&2
  python3 - "$root/target/mujoco/wheel" "$lib" <<'PY'
import glob, sys, zipfile
wheel = glob.glob(sys.argv[1] + "/mujoco-3.17.0-*.whl")[0]
with zipfile.ZipFile(wheel) as z:
    name = next(n for n in z.namelist() if n.endswith("libmujoco.so.3.17.0"))
    with open(sys.argv[2] + "/libmujoco.so.3.17.0", "wb") as f:
        f.write(z.read(name))
PY
  ln -sf libmujoco.so.3.17.0 "$lib/libmujoco.so"
fi
echo "export MUJOCO_DYNAMIC_LINK_DIR='$lib'"
echo "export LD_LIBRARY_PATH='$lib'\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
