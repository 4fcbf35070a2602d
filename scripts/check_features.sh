#!/usr/bin/env bash
# Fails when a dev-dependency turns on a feature of a crate that the normal build does not: then
# `cargo test` and `cargo doc` / the scenes build two versions of every crate above it (with rand or
# rustix that is all of Bevy: CI's docs stage took 158 s before the fix, 27 s after). The fix is a feature-unification entry in the
# package's [dependencies] (see the `either` and `rand` entries) or fewer features on the dev-dependency.
# It does not (and need not) make one package alone build what the workspace builds: `-p impact-map`
# or the Python crate alone lack features that Bevy or numpy turn on, so CI runs the binaries that
# `cargo test --workspace` built and builds its scenes with `--workspace`.
#
#   scripts/check_features.sh            (cargo tree only: no build, a few seconds)
set -euo pipefail
cd "$(dirname "$0")/.."
fail=0
for sel in --workspace "-p impact-map" "-p bevy_impact_map" "-p impact-map-python"; do
    # shellcheck disable=SC2086
    normal="$(cargo tree $sel -e normal,build -f '{p} [{f}]' --prefix none | sed 's/ (\*)$//' | sort -u)"
    # shellcheck disable=SC2086
    with_dev="$(cargo tree $sel -e normal,build,dev -f '{p} [{f}]' --prefix none | sed 's/ (\*)$//' | sort -u)"
    # every crate of the normal build, with its features, must be built the same way in the test build
    missing="$(comm -23 <(echo "$normal") <(echo "$with_dev"))"
    if [ -n "$missing" ]; then
        echo "check_features: $sel: dev-dependencies change the features of:"
        echo "$missing" | while read -r line; do
            key="${line% \[*}"
            echo "  normal build: $line"
            echo "  test build:   $(echo "$with_dev" | grep -F "$key [" | head -1)"
        done
        fail=1
    fi
done
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "check_features: the normal and the test builds use one feature set"
