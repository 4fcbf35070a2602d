#!/usr/bin/env bash
# Drive the teaching scene's keys through the X server in a real window and check that the world and the
# HUD changed. panda_plate runs under Xvfb with software Vulkan (Mesa lavapipe) and writes its state and
# the HUD's status text with --state-log; xdotool focuses the window and types keys through XTEST, as a
# user's keyboard would. Checked, in order:
#   5      experiment type 5        scenario = panda_type05, a restart, the HUD names it
#   k      K_T x 0.5                joint 1's K_T halves, the HUD shows it
#   f      plate friction off       mu = 0, the HUD's parameter panel and change line show it
#   m      next mu                  mu = 0.15
#   Prior  plate up (PageUp)        the plate top rises 2 mm
#   mouse  left-drag on the plate   20 px up: the plate top rises (3 mm to 20 cm), the HUD names the move
#   mouse  right-drag on the plate  50 px right: the plate tilts 10° about its y axis (5° to 15° checked)
#   r      restart                  one restart more, time back near 0
#   space  pause                    paused, the HUD says PAUSED, simulated time stands still
#
#   scripts/window_keys.sh            (needs the dev-profile examples: scripts/screenshot.sh builds them)
#
# Needs the Debian packages xvfb, xauth, libvulkan1, mesa-vulkan-drivers and xdotool: installed with
# apt-get when missing (as root, or through sudo).
set -euo pipefail
cd "$(dirname "$0")/.."
ICD=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json
if ! command -v Xvfb >/dev/null || ! command -v xdotool >/dev/null || [ ! -e "$ICD" ]; then
    echo "== installing xvfb, xauth, libvulkan1, mesa-vulkan-drivers, xdotool"
    SUDO=""
    if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq --no-install-recommends xvfb xauth libvulkan1 mesa-vulkan-drivers xdotool >/dev/null
fi
BIN="${CARGO_TARGET_DIR:-target}/debug/examples/panda_plate"
if [ ! -x "$BIN" ]; then
    echo "== building panda_plate (dev)"
    cargo build --workspace --examples
fi

DISPLAY_NUM=99
while [ -e "/tmp/.X11-unix/X$DISPLAY_NUM" ] || [ -e "/tmp/.X$DISPLAY_NUM-lock" ]; do
    DISPLAY_NUM=$((DISPLAY_NUM + 1))
done
export DISPLAY=":$DISPLAY_NUM"
Xvfb "$DISPLAY" -screen 0 1280x720x24 -nolisten tcp >/tmp/xvfb-$DISPLAY_NUM.log 2>&1 &
XVFB_PID=$!
LOG="$(mktemp -d)/state.txt"
APP_PID=""
cleanup() {
    if [ -n "$APP_PID" ]; then kill "$APP_PID" 2>/dev/null || true; fi
    kill "$XVFB_PID" 2>/dev/null || true
}
trap cleanup EXIT
for _ in $(seq 50); do
    [ -e "/tmp/.X11-unix/X$DISPLAY_NUM" ] && break
    sleep 0.1
done

echo "== running panda_plate on $DISPLAY (llvmpipe), state log $LOG"
env -u WAYLAND_DISPLAY WGPU_BACKEND=vulkan VK_ICD_FILENAMES="$ICD" RUST_LOG="${RUST_LOG:-warn}" \
    timeout 900 "$BIN" --state-log "$LOG" > /tmp/window_keys_app.log 2>&1 &
APP_PID=$!

# wait_for DESCRIPTION SECONDS PYTHON-EXPRESSION: the expression over s (the state: dict of strings, s['hud']
# the status text) and s0 (the state when the step started) must hold within SECONDS of real time
python_check() {
    python3 - "$LOG" "$@" <<'PY'
import sys, time
log, base, seconds, expr = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
def read(path):
    try:
        text = open(path).read()
    except OSError:
        return None
    head, _, hud = text.partition("hud:\n")
    s = dict(l.split("=", 1) for l in head.splitlines() if "=" in l)
    s["hud"] = hud
    return s
s0 = read(base) if base != "-" else None
deadline = time.time() + seconds
while time.time() < deadline:
    s = read(log)
    if s is not None:
        try:
            if eval(expr):
                sys.exit(0)
        except (KeyError, ValueError):
            pass
    time.sleep(0.2)
print("state:", read(log), file=sys.stderr)
sys.exit(1)
PY
}
step() {
    local what="$1" key="$2" seconds="$3" expr="$4"
    cp "$LOG" "$LOG.before"
    if [ -n "$key" ]; then xdotool key --clearmodifiers "$key"; fi
    if python_check "$LOG.before" "$seconds" "$expr"; then
        echo "ok: $what"
    else
        echo "window_keys.sh: FAILED: $what (key '$key'; expected $expr)" >&2
        tail -5 /tmp/window_keys_app.log >&2
        exit 1
    fi
}

if ! python_check - 300 "int(s['frame']) >= 40 and s['scenario'] == 'panda_type01'"; then
    echo "window_keys.sh: the scene did not start (no state log after 300 s)" >&2
    tail -20 /tmp/window_keys_app.log >&2
    exit 1
fi
WID="$(xdotool search --sync --onlyvisible --name 'impact-map')"
# no window manager under Xvfb: give the window the input focus directly
xdotool windowfocus --sync "$WID"
echo "== window $WID focused; sending keys"
step "5: experiment type 5" 5 60 \
    "s['scenario'] == 'panda_type05' and int(s['restarts']) > int(s0['restarts']) and 'panda_type05' in s['hud']"
step "k: K_T x 0.5" k 60 \
    "abs(float(s['kt']) - 0.5 * float(s0['kt'])) < 1e-9 and 'K_T = %.2f' % float(s['kt']) in s['hud']"
step "f: plate friction off" f 60 \
    "float(s['mu']) == 0.0 and 'mu = 0.00' in s['hud'] and '-> 0.00' in s['hud']"
step "m: next mu" m 60 "abs(float(s['mu']) - 0.15) < 1e-9 and 'mu = 0.15' in s['hud']"
step "PageUp: plate 2 mm up" Prior 60 "abs(float(s['plate_z']) - float(s0['plate_z']) - 0.002) < 1e-6"
# wait_frames N: until the scene has drawn N more frames (it reads the cursor and buttons once a frame)
wait_frames() {
    local f0
    f0="$(sed -n 's/^frame=//p' "$LOG")"
    python_check - 60 "int(s['frame']) >= $f0 + $1" || { echo "window_keys.sh: no frames" >&2; exit 1; }
}
# drag BUTTON DX DY WHAT EXPR: press BUTTON on the plate's top centre (the state log's plate_screen),
# move by (DX, DY) px, release; EXPR must then hold
drag() {
    local button="$1" dx="$2" dy="$3" what="$4" expr="$5" at
    at="$(sed -n 's/^plate_screen=//p' "$LOG")"
    if [ -z "$at" ] || [ "$at" = none ]; then echo "window_keys.sh: the plate is not on screen" >&2; exit 1; fi
    cp "$LOG" "$LOG.before"
    xdotool mousemove --window "$WID" $(echo "$at" | awk -F, '{ printf "%d %d", $1, $2 }')
    wait_frames 2
    xdotool mousedown "$button"
    wait_frames 2
    xdotool mousemove_relative -- "$dx" "$dy"
    wait_frames 2
    xdotool mouseup "$button"
    wait_frames 2
    if python_check "$LOG.before" 30 "$expr"; then
        v() { sed -n "s/^$1=//p" "$2"; }
        echo "ok: $what (at $at px: plate top $(v plate_z "$LOG.before") -> $(v plate_z "$LOG") m, tilt $(v plate_tilt_deg "$LOG.before") -> $(v plate_tilt_deg "$LOG")°)"
    else
        echo "window_keys.sh: FAILED: $what (plate at $at; expected $expr)" >&2
        tail -5 /tmp/window_keys_app.log >&2
        exit 1
    fi
}
drag 1 0 -20 "mouse: left-drag on the plate raises it" \
    "0.003 < float(s['plate_z']) - float(s0['plate_z']) < 0.2 and 'plate centre' in s['hud']"
drag 3 50 0 "mouse: right-drag on the plate tilts it" \
    "5.0 < abs(float(s['plate_tilt_deg']) - float(s0['plate_tilt_deg'])) < 15.0"
step "s: slow motion x0.1" s 60 "abs(float(s['speed']) - 0.1) < 1e-12 and 'slow motion x0.1' in s['hud']"
step "s: slow motion x0.01" s 60 "abs(float(s['speed']) - 0.01) < 1e-12 and 'slow motion x0.01' in s['hud']"
step "s: real time again" s 60 "float(s['speed']) == 1.0 and 'slow motion' not in s['hud']"
step "r: restart" r 60 "int(s['restarts']) > int(s0['restarts']) and float(s['time']) < float(s0['time'])"
step "space: pause" space 60 "s['paused'] == 'true' and 'PAUSED' in s['hud'] and 'paused (Space resumes)' in s['hud']"
sleep 1
cp "$LOG" "$LOG.before"
sleep 3
python_check "$LOG.before" 5 "s['time'] == s0['time'] and int(s['frame']) > int(s0['frame'])" \
    || { echo "window_keys.sh: FAILED: time moved while paused" >&2; exit 1; }
echo "ok: paused: simulated time stands still while frames go on"
echo "window_keys OK"
