#!/usr/bin/env bash
# Renders a screenshot of an armlab recording as the current rerun viewer shows it, on a machine
# without display or GPU (not part of CI):
#
#   scripts/render_screenshot.sh [FILE.rrd] [OUT.png] [WIDTHxHEIGHT]
#
# Defaults: records the README's main job (scenes/scara3_wall_contact.toml) with the debug binary
# into a temporary .rrd and writes docs/rerun_wall_contact.png at 1600x1000.
#
# What it installs, once: Xvfb and Mesa's software Vulkan driver (lavapipe) from Debian's packages
# (apt-get, as root), and rerun-sdk 0.41 from PyPI into a venv outside the clone
# (ARMLAB_RERUN_VENV, default ~/.cache/armlab-rerun-viewer). The viewer draws into a private X
# server and writes the PNG itself (--screenshot-to) once the recording is loaded.
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
size=${3:-1600x1000}
out=${2:-$here/docs/rerun_wall_contact.png}
venv=${ARMLAB_RERUN_VENV:-$HOME/.cache/armlab-rerun-viewer}
rerun_version=0.41.0

tmp=$(mktemp -d)
xpid=
cleanup() {
  [ -n "$xpid" ] && kill "$xpid" 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT

if [ $# -ge 1 ]; then
  rrd=$1
else
  rrd=$tmp/scara3_wall_contact.rrd
  bin=${CARGO_TARGET_DIR:-$here/target}/debug/armlab
  [ -x "$bin" ] || (cd "$here" && cargo build)
  "$bin" run "$here/scenes/scara3_wall_contact.toml" --rrd "$rrd" >/dev/null
fi

# Mesa's lavapipe gives wgpu a Vulkan device on the CPU; Xvfb gives the window a display.
# xdotool parks the pointer over the scene text, where hovering shows nothing (Xvfb starts it in
# the middle of the screen: over the 3D view, with a tooltip).
if ! command -v Xvfb >/dev/null || ! command -v xdotool >/dev/null \
  || ! ls /usr/share/vulkan/icd.d/lvp_icd.*.json >/dev/null 2>&1; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq xvfb xdotool mesa-vulkan-drivers \
    libgl1-mesa-dri libegl1 libxkbcommon-x11-0 >/dev/null
fi
if [ ! -x "$venv/bin/rerun" ] || ! "$venv/bin/rerun" --version 2>/dev/null | grep -q "$rerun_version"; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "rerun-sdk==$rerun_version"
fi

# A display number nobody else uses: the first free one from :90 on.
display=90
while [ -e "/tmp/.X11-unix/X$display" ] || [ -e "/tmp/.X$display-lock" ]; do
  display=$((display + 1))
done
Xvfb ":$display" -screen 0 "${size}x24" >/dev/null 2>&1 &
xpid=$!
for _ in $(seq 50); do
  [ -e "/tmp/.X11-unix/X$display" ] && break
  sleep 0.1
done

# The viewer also starts a gRPC server; give it a port of its own so that two renders (or a
# viewer someone has open) do not collide.
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
rm -f "$out"
height=${size#*x}
( for _ in 1 2 3 4 5 6 7 8 9 10; do
    sleep 1
    DISPLAY=":$display" xdotool mousemove 10 $((height * 94 / 100)) 2>/dev/null || true
  done ) &
DISPLAY=":$display" RERUN_ANALYTICS=0 timeout 300 "$venv/bin/rerun" --port "$port" \
  --window-size "$size" --screenshot-to "$out" "$rrd" >"$tmp/viewer.log" 2>&1 || true
if [ ! -s "$out" ]; then
  echo "render_screenshot: no screenshot written; the viewer said:" >&2
  tail -20 "$tmp/viewer.log" >&2
  exit 1
fi
# The viewer may render at twice the window size (its own pixels-per-point): scale the PNG to the
# size asked for, in 256 colours (a screenshot of a UI loses nothing visible), which keeps it small
# enough for the README.
"$venv/bin/python" - "$out" "$size" <<'EOF'
import sys
from PIL import Image
path, size = sys.argv[1], tuple(int(v) for v in sys.argv[2].split("x"))
image = Image.open(path).convert("RGB")
if image.size != size:
    image = image.resize(size, Image.LANCZOS)
image.quantize(256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(path, optimize=True)
EOF
echo "wrote $out"
