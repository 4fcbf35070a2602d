#!/usr/bin/env bash
# Render the main scene (plugin/examples/panda_plate.rs) in a real X window on a virtual display (Xvfb) with
# software Vulkan (Mesa lavapipe), let it run past the first impact, save a screenshot with Bevy's
# screenshot API and check that the PNG is a real rendering (not a single colour).
#
#   scripts/screenshot.sh [OUT.png]        default docs/screenshot.png
#
# Environment: SCREENSHOT_PROFILE=dev|release (default dev: the profile `cargo test` builds, with Bevy
# unoptimised and the physics optimised, so CI builds Bevy once),
# SCREENSHOT_SCENE=panda_plate|planar_rrr|sandbox (default panda_plate).
# Needs the Debian packages xvfb, xauth, libvulkan1 and mesa-vulkan-drivers: installed with apt-get when
# missing (as root, or through sudo).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-docs/screenshot.png}"
PROFILE="${SCREENSHOT_PROFILE:-dev}"
SCENE="${SCREENSHOT_SCENE:-panda_plate}"
ICD=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json

if ! command -v Xvfb >/dev/null || [ ! -e "$ICD" ] || ! ldconfig -p | grep -q libvulkan.so.1; then
    echo "== installing xvfb, xauth, libvulkan1, mesa-vulkan-drivers"
    SUDO=""
    if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq --no-install-recommends xvfb xauth libvulkan1 mesa-vulkan-drivers >/dev/null
fi

echo "== building $SCENE ($PROFILE)"
# every example of the workspace: the same feature set as `cargo test --workspace`, so after the tests
# nothing is rebuilt
cargo build --profile "$PROFILE" --workspace --examples
DIR="$PROFILE"
if [ "$PROFILE" = dev ]; then DIR=debug; fi
BIN="${CARGO_TARGET_DIR:-target}/$DIR/examples/$SCENE"
CHECK="${CARGO_TARGET_DIR:-target}/$DIR/examples/png_check"

# a free display number
DISPLAY_NUM=99
while [ -e "/tmp/.X11-unix/X$DISPLAY_NUM" ] || [ -e "/tmp/.X$DISPLAY_NUM-lock" ]; do
    DISPLAY_NUM=$((DISPLAY_NUM + 1))
done
Xvfb ":$DISPLAY_NUM" -screen 0 1280x720x24 -nolisten tcp >/tmp/xvfb-$DISPLAY_NUM.log 2>&1 &
XVFB_PID=$!
trap 'kill $XVFB_PID 2>/dev/null || true' EXIT
for _ in $(seq 50); do
    [ -e "/tmp/.X11-unix/X$DISPLAY_NUM" ] && break
    sleep 0.1
done

mkdir -p "$(dirname "$OUT")"
rm -f "$OUT"
echo "== running $SCENE on :$DISPLAY_NUM (llvmpipe); capture after the first impact report"
env -u WAYLAND_DISPLAY DISPLAY=":$DISPLAY_NUM" WGPU_BACKEND=vulkan VK_ICD_FILENAMES="$ICD" \
    RUST_LOG="${RUST_LOG:-warn,bevy_impact_map=info}" \
    timeout 900 "$BIN" --screenshot "$OUT"

if [ ! -s "$OUT" ]; then
    echo "screenshot.sh: no PNG written to $OUT" >&2
    exit 1
fi
"$CHECK" "$OUT"
echo "screenshot OK: $OUT"
