#!/usr/bin/env bash
# The web build of the teaching scene in a real browser: builds it (scripts/web.sh), serves the folder on
# 127.0.0.1, opens it in headless Chromium with software WebGL2 (SwiftShader), waits past the first
# impact, saves a screenshot and fails on a blank or black page or a page whose console shows a panic.
#
#   scripts/web_check.sh [OUT.png] [--profile NAME]     default docs/web.png, profile web (scripts/web.sh)
#
# Needs the Debian package chromium (installed with apt-get when missing, as root or through sudo) and
# python3; the build needs what scripts/web.sh installs.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="docs/web.png"
WEB_ARGS=()
while [ $# -gt 0 ]; do
    case "$1" in
        --profile)
            if [ $# -lt 2 ]; then echo "web_check.sh: --profile needs a name" >&2; exit 2; fi
            WEB_ARGS+=(--profile "$2"); shift
            ;;
        -*) echo "web_check.sh: unknown option $1 (usage: scripts/web_check.sh [OUT.png] [--profile NAME])" >&2; exit 2 ;;
        *) OUT="$1" ;;
    esac
    shift
done
if ! command -v chromium >/dev/null; then
    echo "== installing chromium"
    SUDO=""
    if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq --no-install-recommends chromium >/dev/null
fi
# not target/web: that is cargo's own directory for the web profile
DIR="target/site"
scripts/web.sh "$DIR" "${WEB_ARGS[@]}"
PORT=$((8100 + $$ % 800))
python3 -m http.server "$PORT" --bind 127.0.0.1 --directory "$DIR" >/tmp/web_check_http.log 2>&1 &
HTTP_PID=$!
trap 'kill $HTTP_PID 2>/dev/null || true' EXIT
for _ in $(seq 50); do
    python3 -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:$PORT/', timeout=1)" 2>/dev/null && break
    sleep 0.1
done
mkdir -p "$(dirname "$OUT")"
rm -f "$OUT"
python3 scripts/web_check.py "http://127.0.0.1:$PORT/" "$OUT" --timeout "${WEB_CHECK_TIMEOUT:-600}"
# the same check as the window screenshot: not blank, not one colour. Built with --workspace (the features
# of `cargo test --workspace`: after the tests nothing is rebuilt; `cargo run` of the root package alone
# resolves fewer features and rebuilt the core's dependency tree)
cargo build --quiet --workspace --example png_check
"${CARGO_TARGET_DIR:-target}/debug/examples/png_check" "$OUT"
echo "web check OK: $OUT"
