#!/usr/bin/env bash
# The teaching scene (plugin/examples/panda_plate.rs) in a web page: built for wasm32-unknown-unknown with
# WebGL2, bound with wasm-bindgen, written as a static folder (index.html + wasm + js), optionally served.
#
#   scripts/web.sh [OUT_DIR] [--profile NAME] [--serve [PORT]]
#       OUT_DIR default target/site; NAME default web; serve on 127.0.0.1:8080
#   scripts/web.sh --install-only     only what the build needs (the target, wasm-bindgen-cli), then exit
#
# Installs what it needs when missing: the wasm32-unknown-unknown target (rustup) and wasm-bindgen-cli at
# exactly the wasm-bindgen version in Cargo.lock (cargo install --locked; only the `wasm-bindgen` binary,
# without the default `rustls-tls` feature, which only the test runner's downloads use: 2 min 8 s instead
# of 2 min 43 s of compiling alone on 2 cores, 3 min 46 s of CPU instead of 4 min 46 s, 2026-12-23).
# The build uses the `web` profile (release, opt-level "s": what a class should get) unless --profile names
# another, and the plugin's `web` feature. `--profile dev` builds in 9 min 52 s instead of 17 min 7 s on 2
# cores (its dependencies unoptimised but the physics crates, see Cargo.toml): CI checks the page in that
# build. The scene runs on the embedded assets.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="target/site"
SERVE=""
PORT=8080
PROFILE="${WEB_PROFILE:-web}"
INSTALL_ONLY=""
while [ $# -gt 0 ]; do
    case "$1" in
        --serve)
            SERVE=1
            if [ $# -gt 1 ] && [[ "$2" =~ ^[0-9]+$ ]]; then PORT="$2"; shift; fi
            ;;
        --install-only) INSTALL_ONLY=1 ;;
        --profile)
            if [ $# -lt 2 ]; then echo "web.sh: --profile needs a name (web, dev, release)" >&2; exit 2; fi
            PROFILE="$2"; shift
            ;;
        -*) echo "web.sh: unknown option $1 (usage: scripts/web.sh [OUT_DIR] [--profile NAME] [--serve [PORT]])" >&2; exit 2 ;;
        *) OUT="$1" ;;
    esac
    shift
done

if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    echo "== rustup target add wasm32-unknown-unknown"
    rustup target add wasm32-unknown-unknown
fi
WB_VERSION="$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)"
if [ -z "$WB_VERSION" ]; then echo "web.sh: no wasm-bindgen in Cargo.lock" >&2; exit 1; fi
if ! command -v wasm-bindgen >/dev/null || [ "$(wasm-bindgen --version | awk '{print $2}')" != "$WB_VERSION" ]; then
    WB_ARGS=(wasm-bindgen-cli --version "$WB_VERSION" --no-default-features --bin wasm-bindgen)
    echo "== cargo install --locked ${WB_ARGS[*]} (the version in Cargo.lock)"
    if ! cargo install --locked "${WB_ARGS[@]}"; then
        # a registry index that lacks one of the CLI's own locked dependencies (measured here: webpki-roots
        # 1.0.11, locked for every feature set, so also without TLS) refuses --locked; the CLI's version,
        # which is what must match, stays pinned
        echo "== --locked refused by this registry index; installing $WB_VERSION with current dependencies"
        cargo install "${WB_ARGS[@]}"
    fi
fi

if [ -n "$INSTALL_ONLY" ]; then
    echo "== wasm32-unknown-unknown and wasm-bindgen $WB_VERSION are installed"
    exit 0
fi

echo "== building panda_plate for wasm32-unknown-unknown (profile $PROFILE, feature web)"
START=$SECONDS
# WEB_TARGET_DIR: a target directory for this build alone (CI builds the page in the background in its
# own, so that it never waits for the lock of the directory the other stages build in)
TARGET_DIR="${WEB_TARGET_DIR:-${CARGO_TARGET_DIR:-target}}"
CARGO_TARGET_DIR="$TARGET_DIR" cargo build --profile "$PROFILE" --target wasm32-unknown-unknown -p bevy_impact_map --features web --example panda_plate
echo "== built in $((SECONDS - START)) s"
# cargo's directory for a profile: dev's is debug, the others carry their own name
PROFILE_DIR="$PROFILE"
if [ "$PROFILE" = dev ]; then PROFILE_DIR=debug; fi
WASM="$TARGET_DIR/wasm32-unknown-unknown/$PROFILE_DIR/examples/panda_plate.wasm"
TMP="$OUT.tmp"
rm -rf "$TMP"
mkdir -p "$TMP"
wasm-bindgen --no-typescript --target web --out-dir "$TMP" --out-name panda_plate "$WASM"
cp web/index.html "$TMP/index.html"
# replace the folder whole: a server never sees half of it
rm -rf "$OUT"
mv "$TMP" "$OUT"
echo "== $OUT: $(du -b "$OUT/panda_plate_bg.wasm" | awk '{printf "%.1f MB wasm", $1 / 1e6}'), $(ls "$OUT" | tr '\n' ' ')"
if [ -n "$SERVE" ]; then
    echo "== serving $OUT on http://127.0.0.1:$PORT/ (Ctrl-C stops)"
    exec python3 -m http.server "$PORT" --bind 127.0.0.1 --directory "$OUT"
fi
