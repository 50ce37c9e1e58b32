#!/bin/sh
# Runs a script in a real Blender window on a virtual X server (Xvfb), with a throwaway user
# configuration: blender_tests/window/check_addon.py (default) or benchmarks/ui_gaps.py.
# Needs xvfb, xdotool and imagemagick (apt-get install -y xvfb xdotool imagemagick) and `make addon`.
set -eu
cd "$(dirname "$0")/.."
script="${1:-blender_tests/window/check_addon.py}"
display="${FLOWMOTION_DISPLAY:-:99}"
home="$(mktemp -d)"
Xvfb "$display" -screen 0 1600x1000x24 >/dev/null 2>&1 &
xvfb=$!
trap 'kill "$xvfb" 2>/dev/null; rm -rf "$home"' EXIT
sleep 2
DISPLAY="$display" LIBGL_ALWAYS_SOFTWARE=1 OMP_WAIT_POLICY=PASSIVE \
    BLENDER_USER_CONFIG="$home/config" BLENDER_USER_SCRIPTS="$home/scripts" \
    blender --factory-startup --python "$script"
