#!/usr/bin/env bash
# Replay a corpus of bad inputs against the release CLI (issue 14). Fails on an exit code other than
# 0 or 2, on more than 3 lines of stderr, on NaN / inf / null in stdout, or on a run over 20 s.
# Then SIGTERM, SIGHUP and SIGINT mid-run: exit 143, 129 and 130 with no temporary file left.
# Prints a summary: cases, exit codes seen, and the peak RSS of the large cases.
#
#   scripts/hostile_inputs.sh [BINARY]      (default: target/release/impact-map, built when missing)
set -uo pipefail
cd "$(dirname "$0")/.."
BIN="${1:-target/release/impact-map}"
if [ ! -x "$BIN" ]; then
    cargo build --release --quiet --bin impact-map || exit 1
fi
BIN="$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN")"
W="$(mktemp -d)"
trap 'rm -rf "$W"' EXIT
A="$PWD/assets"

# ---- the corpus's files ------------------------------------------------------------------------
cp "$A/panda.urdf" "$W/panda.urdf"
python3 - "$W" "$A" <<'EOF'
import os, sys, re, random
w, a = sys.argv[1], sys.argv[2]
urdf = open(os.path.join(a, "panda.urdf")).read()
toml = open(os.path.join(a, "panda.toml")).read()
sc = open(os.path.join(a, "scenarios", "planar_rrr_30deg.toml")).read()
sc = sc.replace('robot = "../planar_rrr.toml"', 'robot = "%s/planar_rrr.toml"' % a)
def put(name, text):
    open(os.path.join(w, name), "w").write(text)
# URDF
put("trunc.urdf", urdf[: len(urdf) // 2])
put("float.urdf", urdf.replace('value="3.06"', 'value="3.x6"', 1) if 'value="3.06"' in urdf else re.sub(r'mass value="[^"]+"', 'mass value="abc"', urdf, count=1))
put("nan_mass.urdf", re.sub(r'mass value="[^"]+"', 'mass value="nan"', urdf, count=1))
put("huge_mass.urdf", re.sub(r'mass value="[^"]+"', 'mass value="1e308"', urdf, count=1))
put("axis.urdf", re.sub(r'axis xyz="[^"]+"', 'axis xyz="1e308 1e308 0"', urdf, count=1))
put("zero_axis.urdf", re.sub(r'axis xyz="[^"]+"', 'axis xyz="0 0 0"', urdf, count=1))
put("deep.urdf", "<robot name=\"r\">" + "<a>" * 20000 + "</a>" * 20000 + "</robot>")
put("unknown.urdf", urdf.replace("<link", "<lnk", 1))
put("empty.urdf", "")
put("binary.urdf", "\x00\x01\x02" * 100)
random.seed(1)
for k in range(20):
    b = bytearray(urdf, "utf-8")
    for _ in range(8):
        p = random.randrange(len(b)); b[p] = random.randrange(256)
    open(os.path.join(w, "garbled%02d.urdf" % k), "wb").write(bytes(b))
# robot files
def robot(name, body):
    put(name, body.replace('urdf = "panda.urdf"', 'urdf = "%s/panda.urdf"' % w))
robot("robot_ok.toml", toml)
for name, pat, rep in [
    ("robot_nan.toml", r"stiffness = \S+", "stiffness = nan"),
    ("robot_huge_gain.toml", r"torque_gain = \S+", "torque_gain = 1e308"),
    ("robot_neg_radius.toml", r"end_effector_radius = \S+", "end_effector_radius = -1"),
    ("robot_unknown_key.toml", r"^name", "colour = 1\nname"),
]:
    robot(name, re.sub(pat, rep, toml, count=1, flags=re.M))
robot("robot_dev_zero.toml", toml.replace('urdf = "panda.urdf"', 'urdf = "/dev/zero"'))
# scenarios
put("sc_ok.toml", sc)
for name, key, val in [
    ("sc_max_speed_nan.toml", "max_speed", "nan"), ("sc_max_speed_0.toml", "max_speed", "0"),
    ("sc_dt_tiny.toml", "dt", "1e-12"), ("sc_substeps.toml", "contact_substeps", "100000000"),
    ("sc_duration.toml", "duration", "1e12"), ("sc_dt_neg.toml", "dt", "-1"),
    ("sc_frozen_0.toml", "frozen_steps", "0"), ("sc_frozen_big.toml", "frozen_steps", "100000"),
    ("sc_frozen_neg.toml", "frozen_steps", "-1"),
]:
    if re.search(r"^%s\s*=" % key, sc, flags=re.M):
        put(name, re.sub(r"^%s\s*=.*$" % key, "%s = %s" % (key, val), sc, count=1, flags=re.M))
    elif key == "duration":
        put(name, re.sub(r"^(name\s*=.*)$", r"\1\nduration = %s" % val, sc, count=1, flags=re.M))
    else:
        put(name, sc + "\n[simulation]\n%s = %s\n" % (key, val) if "[simulation]" not in sc else sc.replace("[simulation]", "[simulation]\n%s = %s" % (key, val)))
put("sc_plate_nan.toml", re.sub(r"centre = \[[^\]]*\]", "centre = [nan, 0, 0]", sc, count=1))
put("sc_exponent.toml", sc + "\n[contact]\nexponent = 1e308\n")
put("sc_bad_toml.toml", sc.replace("=", "==", 1))
# cases JSON
put("cases_ok.json", '[{"q": [0,0.2,0,-2,0,2.2,0.785], "qdot": [0,0.5,0,0.3,0,-0.3,0]}]')
put("cases_huge.json", '[{"q": [0,0.2,0,-2,0,2.2,0.785], "qdot": [0,1e308,0,0.3,0,-0.3,0]}]')
put("cases_short.json", '[{"q": [0,0.2], "qdot": [0,0.5]}]')
put("cases_mu_key.json", '[{"q": [0,0.2,0,-2,0,2.2,0.785], "qdot": [0,0.5,0,0.3,0,-0.3,0], "Mu": 0.5}]')
put("cases_notarray.json", '{"q": 1}')
put("cases_bad.json", '[{"q": [0,0.2,0,-2,0,2.2,0.785], "qdot": ')
put("cases_nan.json", '[{"q": [0,NaN,0,-2,0,2.2,0.785], "qdot": [0,0.5,0,0.3,0,-0.3,0]}]')
put("cases_many.json", "[" + ",".join(['{"q": [0,0.2,0,-2,0,2.2,0.785], "qdot": [0,0.5,0,0.3,0,-0.3,0]}'] * 20000) + "]")
# recordings
hdr = "t," + ",".join("q%d" % j for j in range(1, 8))
def rec(name, f, n=400):
    put(name, hdr + "\n" + "\n".join(",".join([repr(i * 1e-3)] + [repr(f(i, j)) for j in range(7)]) for i in range(n)) + "\n")
rec("rec_huge.csv", lambda i, j: (1e300 * (i * 1e-3 - 0.1)) if i > 100 else 0.0)
rec("rec_flat.csv", lambda i, j: 0.0)
rec("rec_short.csv", lambda i, j: 0.0, n=10)
put("rec_dup.csv", "t,q1,q1\n0,1,2\n0.001,1,2\n")
put("rec_nan.csv", hdr + "\n0," + ",".join(["nan"] * 7) + "\n")
put("rec_back.csv", hdr + "\n" + "\n".join(",".join([repr((i if i != 50 else 40) * 1e-3)] + ["0"] * 7) for i in range(100)) + "\n")
put("rec_ragged.csv", hdr + "\n0,1,2\n")
# third pass (issue 34): a 300 004-column header (was quadratic: over 60 s), a huge plate mu (hung),
# an unbounded max_steps
put("rec_wide.csv", "t," + ",".join("c%d" % j for j in range(300003)) + "\n")
put("sc_mu_huge.toml", re.sub(r"^mu = .*$", "mu = 1e9", sc, count=1, flags=re.M) if re.search(r"^mu = ", sc, flags=re.M) else sc.replace("[plate]", "[plate]\nmu = 1e9"))
put("sc_max_steps.toml", sc + "\n[simulation]\nmax_steps = 1000000000000\n" if "[simulation]" not in sc else sc.replace("[simulation]", "[simulation]\nmax_steps = 1000000000000"))
EOF
mkfifo "$W/fifo"

# ---- the corpus: one command line per entry (run from $W) ----------------------------------------
read -r -d '' CORPUS <<EOF
model --q 0,0,0,-1.571,0,1.571,0.785 --qdot 1e308,0,0,0,0,0,0
model --q 0,0,0,-1.571,0,1.571
model --q nan,0,0,-1.571,0,1.571,0.785
model --q 0,0,0,-1.571,0,1.571,0.785 --robot robot_huge_gain.toml
model --q 0,0,0,-1.571,0,1.571,0.785 --robot robot_nan.toml
model --q 0,0,0,-1.571,0,1.571,0.785 --robot robot_neg_radius.toml
model --q 0,0,0,-1.571,0,1.571,0.785 --robot robot_unknown_key.toml
model --q 0,0,0,-1.571,0,1.571,0.785 --robot robot_dev_zero.toml
model --q 0,0,0,-1.571,0,1.571,0.785 --robot missing.toml
model --q 1e400,0,0,-1.571,0,1.571,0.785
model --q ,,,,,,
model --q 0x10,0,0,0,0,0,0
predict --cases cases_ok.json --mu -0.5
predict --cases cases_ok.json --mu nan
predict --cases cases_ok.json --restitution 2
predict --cases cases_huge.json
predict --cases cases_short.json
predict --cases cases_mu_key.json
predict --cases cases_notarray.json
predict --cases cases_bad.json
predict --cases cases_nan.json
predict --cases missing.json
predict --cases /dev/null
predict --cases cases_ok.json --inertia motor
simulate sc_ok.toml --json
simulate sc_max_speed_nan.toml
simulate sc_max_speed_0.toml
simulate sc_dt_tiny.toml
simulate sc_substeps.toml
simulate sc_duration.toml
simulate sc_dt_neg.toml
simulate sc_plate_nan.toml
simulate sc_exponent.toml
simulate sc_bad_toml.toml
simulate missing_scenario
simulate planar_rrr_30deg --out fifo
simulate planar_rrr_30deg --out /
simulate planar_rrr_30deg --rigid soft
rapier planar_rrr_30deg --duration 1e12
rapier planar_rrr_30deg --duration -1
rapier planar_rrr_30deg --duration nan
sweep planar_rrr --angles 30 --speeds 0
sweep planar_rrr --angles 30 --speeds 1e-300
sweep planar_rrr --angles 30 --speeds 1e308
sweep planar_rrr --angles 90
sweep planar_rrr --angles 0
sweep planar_rrr --angles nan
analyze rec_huge.csv
analyze rec_flat.csv
analyze rec_short.csv
analyze rec_dup.csv
analyze rec_nan.csv
analyze rec_back.csv
analyze rec_ragged.csv
analyze missing.csv
analyze rec_flat.csv --normal 0,0,0
analyze rec_flat.csv --mu nan
campaign --reps 1000000000 --out out_reps
campaign --types 11 --out out_types
campaign --types 0-3 --out out_types
campaign --shard 3/2 --out out_shard
campaign --plate-mu -0.5 --out out_mu
campaign --kt-factor 0 --out out_kt
identify rec_flat.csv
identify missing.csv
identify rec_huge.csv --params stiffness
identify rec_flat.csv --bootstrap 1000000000
identify rec_flat.csv ./rec_flat.csv
campaign --types 1,1 --out out_dup_types
campaign --types 1 --reps 1 --out rec_flat.csv
campaign --types 1 --reps 1 --out out_rec --recordings out_rec/recs
rapier planar_rrr_30deg --duration 1e-300
simulate sc_mu_huge.toml
simulate sc_max_steps.toml
analyze rec_wide.csv
EOF
for f in "$W"/trunc.urdf "$W"/float.urdf "$W"/nan_mass.urdf "$W"/huge_mass.urdf "$W"/axis.urdf \
    "$W"/zero_axis.urdf "$W"/deep.urdf "$W"/unknown.urdf "$W"/empty.urdf "$W"/binary.urdf "$W"/garbled*.urdf; do
    n="$(basename "$f" .urdf)"
    python3 - "$W" "$n" <<'EOF'
import sys, os
w, n = sys.argv[1], sys.argv[2]
t = open(os.path.join(w, "robot_ok.toml")).read().replace(os.path.join(w, "panda.urdf"), os.path.join(w, n + ".urdf"))
open(os.path.join(w, "robot_" + n + ".toml"), "w").write(t)
EOF
    CORPUS+=$'\n'"model --q 0,0,0,-1.571,0,1.571,0.785 --robot robot_$n.toml"
done
LARGE=("predict --cases cases_many.json" "model --q 0,0,0,-1.571,0,1.571,0.785 --robot robot_dev_zero.toml" "campaign --reps 1000000000 --out out_reps")

fail=0
total=0
declare -A codes
while IFS= read -r line; do
    [ -z "$line" ] && continue
    total=$((total + 1))
    # shellcheck disable=SC2086
    (cd "$W" && timeout 20 /usr/bin/time -f "%M" -o "$W/rss" "$BIN" $line > "$W/out" 2> "$W/err")
    rc=$?
    codes[$rc]=$(( ${codes[$rc]:-0} + 1 ))
    errlines=$(wc -l < "$W/err")
    problem=""
    if [ "$rc" -ne 0 ] && [ "$rc" -ne 2 ]; then problem="exit $rc"; fi
    if [ "$rc" -eq 124 ]; then problem="over 20 s"; fi
    if [ "$errlines" -gt 3 ]; then problem="$problem; stderr has $errlines lines"; fi
    if grep -qiwE "nan|inf|-inf|null" "$W/out"; then problem="$problem; NaN/inf/null in stdout"; fi
    if [ -n "$problem" ]; then
        fail=$((fail + 1))
        echo "FAIL: impact-map $line: $problem"
        head -3 "$W/err" | sed 's/^/    stderr: /'
    fi
done <<< "$CORPUS"
for line in "${LARGE[@]}"; do
    (cd "$W" && /usr/bin/time -f "%M" -o "$W/rss" "$BIN" $line > /dev/null 2>&1)
    echo "peak RSS $(cat "$W/rss" | tail -1) kB: impact-map $line"
done
# SIGTERM and SIGHUP mid-run are handled like SIGINT: temporary files removed, exit 143 and 129
for sig in TERM HUP INT; do
    total=$((total + 1))
    (cd "$W" && exec "$BIN" rapier planar_rrr_30deg --duration 100 > /dev/null 2> "$W/err") &
    pid=$!
    sleep 1
    kill -s "$sig" "$pid"
    wait "$pid"
    rc=$?
    want=$((128 + $(kill -l "$sig")))
    codes[$rc]=$(( ${codes[$rc]:-0} + 1 ))
    if [ "$rc" -ne "$want" ] || ls -a "$W" | grep -q '\.tmp'; then
        fail=$((fail + 1))
        echo "FAIL: SIG$sig during rapier: exit $rc (want $want) or a temporary file left"
    fi
done
summary=""
for c in "${!codes[@]}"; do summary="$summary exit $c: ${codes[$c]};"; done
echo "hostile inputs: $total cases,$summary $fail failed"
[ "$fail" -eq 0 ]
