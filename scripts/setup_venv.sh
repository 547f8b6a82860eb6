#!/usr/bin/env bash
# The Python peers armlab is measured against, in a venv kept outside the clone:
# example-robot-data (real-world URDFs: tests/real_world_urdf.rs), Pinocchio (`pin`) and MuJoCo
# (comparison scripts). Tests that need it skip with a message when it is absent.
#   scripts/setup_venv.sh            # venv at $ARMLAB_VENV, default ~/.cache/armlab-venv
set -euo pipefail
venv="${ARMLAB_VENV:-$HOME/.cache/armlab-venv}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q example-robot-data pin mujoco
echo "armlab: peers installed in $venv"
