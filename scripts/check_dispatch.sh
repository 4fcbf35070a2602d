#!/usr/bin/env bash
# The dynamics kernels' AVX2 and baseline copies give the same bits: examples/kernel_fingerprint.rs hashes
# the outputs of predict, CRBA, RNEA, ABA, the Cholesky solve and the body poses over 20 000 Panda states,
# once with the runtime dispatch (default features: the AVX2 copies on a CPU with AVX2) and once without
# (--no-default-features: multiversion's static dispatch, the baseline copies). Exit 1 if they differ.
# Usage: scripts/check_dispatch.sh [cargo profile flags, e.g. --release]
# KERNEL_FINGERPRINT_WITH=PATH: the default-features binary already built (CI: the one `cargo test
# --workspace` built, whose feature set `cargo run -p impact-map` would not reuse).
set -euo pipefail
cd "$(dirname "$0")/.."
if grep -q avx2 /proc/cpuinfo 2>/dev/null; then
    echo "this CPU has AVX2: the runtime dispatch runs the AVX2 copies"
else
    echo "this CPU has no AVX2: both runs use the baseline copies (the check is then trivial)"
fi
if [ -n "${KERNEL_FINGERPRINT_WITH:-}" ]; then
    with=$("$KERNEL_FINGERPRINT_WITH")
else
    with=$(cargo run --quiet "$@" -p impact-map --example kernel_fingerprint)
fi
without=$(cargo run --quiet "$@" -p impact-map --no-default-features --example kernel_fingerprint)
echo "with the runtime dispatch:    $with"
echo "without (static, baseline):   $without"
if [ "${with%% *}" != "${without%% *}" ]; then
    echo "check_dispatch: the AVX2 and the baseline kernels differ"
    exit 1
fi
echo "check_dispatch: the same bits"
