#!/usr/bin/env bash
# The whole test suite (the README's second command; .ci/run runs exactly this):
#  1. the venv outside the clone (scripts/setup_venv.sh: pinned peers, maturin, pytest, Ray),
#     first, so that the Rust tests that read example-robot-data's URDFs run rather than skip;
#  2. cargo test, then examples/custom_controller.rs;
#  3. the Python package built into that venv by maturin, in the same target directory and dev
#     profile as step 1, so that only the extension crate itself compiles;
#  4. pytest (python/tests: the package against the armlab binary step 1 built);
#  5. examples/seed000_table.py with matplotlib's non-interactive backend.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-$PWD/target}"
export CARGO_TARGET_DIR="$target"
venv="${ARMLAB_VENV:-$HOME/.cache/armlab-venv}"
export ARMLAB_VENV="$venv"
export PIP_CACHE_DIR="${PIP_CACHE_DIR:-$HOME/.cache/armlab-pip}"

scripts/setup_venv.sh

cargo test
# The README's own-controller example: a law written outside src/, registered and run on a
# shipped contact scene, checked against the scene's theory.
cargo run -q --example custom_controller

# maturin from the venv, without an isolated build environment (nothing to download again).
PATH="$venv/bin:$PATH" "$venv/bin/pip" install -q --disable-pip-version-check \
    --no-build-isolation --no-deps --force-reinstall ./python

scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
ARMLAB_BIN="$target/debug/armlab" "$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
MPLBACKEND=Agg "$venv/bin/python" examples/seed000_table.py --out "$scratch/seed000_table.png"
echo "armlab: all tests passed"
