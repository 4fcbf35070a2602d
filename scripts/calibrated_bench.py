#!/usr/bin/env python3
"""Issue 13's speed targets, measured against the machine state they were set in.

This project's 2-core virtual machine runs the same binary up to 2x slower or faster from one hour, or
one minute, to the next (benches/results/performance.md). The targets of issue 13 were set against one
state: README's first performance table, measured at commit acc5176 (2026-12-15), in which for instance
`predict_panda` took 0.80 us. A median measured today is therefore not comparable with a target by
itself. This script builds the bench binaries of that commit (a git worktree under
target/calibration/, the same target directory, so the dependencies are shared) and of the working
tree, runs the two in turn for several rounds, and estimates each current figure in the reference state
as `reference figure x (current / reference-commit)`, one ratio per round from runs a few seconds
apart; it prints the median and range of those estimates beside the target. Both binaries slow down
together with the machine: the ratio is what a round measures, the reference figure turns it into
the table's state. It assumes that the machine's changes of speed scale both binaries alike; the
spread of the per-round estimates shows how far that holds.

    python3 scripts/calibrated_bench.py            # 5 rounds, every row
    python3 scripts/calibrated_bench.py --rounds 8 --only predict_panda headless_report

The rows: the criterion benches of TARGETS and the plugin's headless_report (HEADLESS_REF, HEADLESS_NOW:
the reference commit's example printed one rate, which serves as the speed probe for the current
example's two executors).

Single core, unpinned (as the reference figures were measured); criterion's point estimates with
`--measurement-time` seconds (default 2) after 1 s of warm-up. Not a CI stage: it times.
"""

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys

REFERENCE = "acc5176"
# name, bench target, filter at the reference commit, filter now, reference figure [µs] (README's
# first table at acc5176), target [µs] (issue 13); lower is better
TARGETS = [
    ("predict_panda", "predictor", "predict_panda$", "predict_panda$", 0.80, 0.5),
    ("forward_kinematics_placements", "dynamics", "forward_kinematics_placements$",
     "forward_kinematics_placements$", 0.149, 0.21),
    # the reference commit's default scheme (exact stages) against today's default (multirate)
    ("panda_impact_1s", "simulator", "panda_impact_1s/torque_loop$",
     "panda_impact_1s/multirate$", 27.4e3, 10e3),
    # the reference commit's explicit coupling (its default) against today's implicit one
    ("rapier_panda_1s/rigid", "rapier", "rapier_panda_1s/rigid$", "rapier_panda_1s/rigid$",
     199e3, 100e3),
    ("rapier_panda_1s/hunt_crossley", "rapier", "rapier_panda_1s/hunt_crossley$",
     "rapier_panda_1s/hunt_crossley$", 705e3, 100e3),
]
# The Bevy app with physics alone: the plugin's `headless_report` (release, headless). The reference
# commit's printed one rate, with Bevy's multi-threaded executor, 3.4× real time in README at acc5176
# (2026-12-15); the current one prints medians of 5 rounds with the multi-threaded executor, with the
# single-threaded one and for the bare world. Each current rate is estimated against the reference
# binary's multi-threaded rate, used as the machine's speed probe. Target ≥ 10× (issue 13); higher is
# better.
HEADLESS_REF = (re.compile(r"\(([\d.]+)x real time\)"), 3.4, 10.0)
HEADLESS_NOW = [
    ("multi-threaded executor", re.compile(r"multi-threaded executor \(Bevy's default\): ([\d.]+)x")),
    ("single-threaded executor", re.compile(r"single-threaded executor: ([\d.]+)x")),
]
UNITS = {"ps": 1e-6, "ns": 1e-3, "µs": 1.0, "us": 1.0, "ms": 1e3, "s": 1e6}
TIME = re.compile(r"time:\s*\[\S+ \S+ (\S+) (\S+) \S+ \S+\]")


def cargo_executables(tree, target_dir, args):
    """Run `cargo <args> --message-format=json` in `tree`; {target name: executable} of what it built."""
    out = subprocess.run(
        ["cargo"] + args + ["--message-format=json"],
        cwd=tree, check=True, stdout=subprocess.PIPE, text=True,
        env={**os.environ, "CARGO_TARGET_DIR": target_dir}).stdout
    exe = {}
    for line in out.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable"):
            exe[msg["target"]["name"]] = msg["executable"]
    return exe


def build(tree, benches, target_dir):
    """Build the bench targets of the package in `tree`; {bench name: executable}."""
    exe = cargo_executables(tree, target_dir, ["bench", "-p", "impact-map", "--no-run"]
                            + [a for b in sorted(benches) for a in ("--bench", b)])
    missing = set(benches) - set(exe)
    if missing:
        sys.exit(f"calibrated_bench: no executable for {sorted(missing)} in {tree}")
    return exe


def build_headless(tree, target_dir, tag):
    """Build the plugin's headless_report in `tree` (release, no default features); a copy of it
    (both builds write the same target/release/examples/headless_report)."""
    exe = cargo_executables(tree, target_dir, [
        "build", "--release", "-p", "bevy_impact_map", "--no-default-features",
        "--example", "headless_report"])
    if "headless_report" not in exe:
        sys.exit(f"calibrated_bench: no headless_report in {tree}")
    copy = os.path.join(target_dir, "calibration", f"headless_report-{tag}")
    shutil.copy2(exe["headless_report"], copy)
    return copy


def run_headless(binary, patterns):
    """The rates [× real time] that `patterns` find in headless_report's stderr."""
    out = subprocess.run([binary], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         text=True).stderr
    rates = []
    for pattern in patterns:
        m = pattern.search(out)
        if not m:
            sys.exit(f"calibrated_bench: no rate from {binary}:\n{out}")
        rates.append(float(m.group(1)))
    return rates


def reference_tree(root):
    """A worktree of REFERENCE under target/calibration/ (made once)."""
    path = os.path.join(root, "target", "calibration", f"src-{REFERENCE}")
    if not os.path.isdir(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        subprocess.run(["git", "worktree", "add", "--detach", "-f", path, REFERENCE],
                       cwd=root, check=True, stdout=subprocess.DEVNULL)
    return path


def run_once(binary, filt, seconds):
    """Criterion's point estimate [µs] of the bench `filt`."""
    out = subprocess.run(
        [binary, "--bench", filt, "--noplot", "--measurement-time", str(seconds),
         "--warm-up-time", "1"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True).stdout
    m = TIME.search(out)
    if not m:
        sys.exit(f"calibrated_bench: no time for {filt!r} from {binary}:\n{out}")
    return float(m.group(1)) * UNITS[m.group(2)]


def in_turn(r, pair):
    """The two runs of round `r`: in order on even rounds, reversed on odd ones."""
    return pair if r % 2 == 0 else pair[::-1]


def row(label, old, new, ref, target, show, lower_is_better):
    """One Markdown row: medians of both binaries and of the estimates `ref × new / old` per round."""
    est = sorted(ref * y / x for x, y in zip(old, new))
    med = statistics.median(est)
    verdict = "met" if (med <= target if lower_is_better else med >= target) else "not met"
    bound = "≤" if lower_is_better else "≥"
    return (f"| {label} | {show(statistics.median(old))} | {show(statistics.median(new))} | "
            f"**{show(med)}** ({show(est[0])}–{show(est[-1])}) | {show(ref)} | "
            f"{bound} {show(target)}: {verdict} |")


def fmt(us):
    return f"{us:.3f} µs" if us < 1 else (f"{us:.3g} µs" if us < 1e3 else f"{us / 1e3:.3g} ms")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--measurement-time", type=float, default=2.0)
    ap.add_argument("--only", nargs="*", help="names of the rows (default: all)")
    a = ap.parse_args()
    rows = [t for t in TARGETS if not a.only or t[0] in a.only]
    headless = not a.only or "headless_report" in a.only
    if not rows and not headless:
        sys.exit(f"calibrated_bench: no row named {a.only}; rows: {[t[0] for t in TARGETS]}")
    root = subprocess.run(["git", "rev-parse", "--show-toplevel"], check=True,
                          stdout=subprocess.PIPE, text=True).stdout.strip()
    target_dir = os.path.join(root, "target")
    benches = {t[1] for t in rows}
    ref_tree = reference_tree(root)
    old = build(ref_tree, benches, target_dir) if rows else {}
    new = build(root, benches, target_dir) if rows else {}
    if headless:
        hl = (build_headless(ref_tree, target_dir, REFERENCE),
              build_headless(root, target_dir, "current"))
    got = {t[0]: ([], []) for t in rows}
    hl_old, hl_new = [], []
    for r in range(a.rounds):
        if headless:
            pair = [(hl[0], [HEADLESS_REF[0]], hl_old), (hl[1], [p for _, p in HEADLESS_NOW], hl_new)]
            for binary, patterns, into in in_turn(r, pair):
                into.append(run_headless(binary, patterns))
        for name, bench, f_old, f_new, _, _ in rows:
            pair = [(old[bench], f_old, 0), (new[bench], f_new, 1)]
            for binary, filt, k in in_turn(r, pair):
                got[name][k].append(run_once(binary, filt, a.measurement_time))
        print(f"round {r + 1}/{a.rounds} done", file=sys.stderr)
    print(f"| bench | {REFERENCE} now | current now | estimate in {REFERENCE}'s state "
          "(median, range) | reference figure | target |")
    print("|---|---|---|---|---|---|")
    for name, _, _, _, ref, target in rows:
        print(row(f"`{name}`", *got[name], ref, target, fmt, True))
    if headless:
        _, ref, target = HEADLESS_REF
        probe = [x[0] for x in hl_old]  # the reference app's multi-threaded rate
        for k, (label, _) in enumerate(HEADLESS_NOW):
            print(row(f"`headless_report`, {label} (probe: {REFERENCE}'s multi-threaded)", probe,
                      [x[k] for x in hl_new], ref, target, lambda v: f"{v:.2f}×", False))
    print(f"\n{a.rounds} rounds, the two binaries in turn (order alternating), "
          f"--measurement-time {a.measurement_time:g}")


if __name__ == "__main__":
    main()
