#!/usr/bin/env bash
# The venv outside the clone that the test command (scripts/test.sh) uses: the Python peers
# armlab is measured against (example-robot-data's URDFs for tests/real_world_urdf.rs, Pinocchio,
# MuJoCo) and what builds and tests the Python package (maturin, pytest, Ray, matplotlib), all
# pinned in python/requirements-test.txt. pip's cache also lives outside the clone.
#   scripts/setup_venv.sh            # venv at $ARMLAB_VENV, default ~/.cache/armlab-venv
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${ARMLAB_VENV:-$HOME/.cache/armlab-venv}"
export PIP_CACHE_DIR="${PIP_CACHE_DIR:-$HOME/.cache/armlab-pip}"
if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
"$venv/bin/pip" install -q --disable-pip-version-check -r python/requirements-test.txt
echo "armlab: Python requirements installed in $venv"
