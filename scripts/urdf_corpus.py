#!/usr/bin/env python3
"""Load every URDF of the `example-robot-data` package with impact_map and with Pinocchio, and compare.

Usage:
    python scripts/urdf_corpus.py [--robots DIR] [--configs 20] [--tolerance 1e-12] [--json OUT]

Needs `impact_map` (pip install ./python), `pin` (Pinocchio) and `example-robot-data` in the same
interpreter. DIR defaults to the package's `cmeel.prefix/share/example-robot-data/robots`.

Every URDF is loaded unmodified as a fixed-base model (no root joint), by `impact_map.robot_init`
(a robot file with placeholder actuators; the contact frame is the deepest leaf link) and by
`pinocchio.buildModelFromUrdf`. Joints are matched by name; a continuous joint's Pinocchio
coordinates are (cos q, sin q). Over CONFIGS configurations (joints uniform in their limits, or in
[-pi, pi] / [-1, 1] m without limits; seed 1) it takes the largest error, relative to the largest
entry of Pinocchio's quantity, of M(q) (crba), g(q), h(q, qdot) = C qdot + g (rnea with zero
acceleration, qdot uniform in [-1, 1]) and the linear Jacobian of the contact point (the sphere's
lowest point below the contact frame for the normal +z).

It prints one line per file (loaded or refused with the loader's message, nv, the four errors) and
a summary, and exits 1 when fewer than 90 % of the files load, when a loaded file disagrees beyond
the tolerance, when `bolt.urdf` does not load, or when the robot file written for Talos
(`talos_full_v2.urdf`) is not accepted by `Robot.from_file` and `Robot.predict`.
"""
import argparse
import json
import math
import os
import sys
import tempfile

import numpy as np

import impact_map
import pinocchio as pin


def default_robots_dir():
    for p in sys.path:
        d = os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots")
        if os.path.isdir(d):
            return d
    return None


def robot_from_urdf(urdf, tmp):
    """impact_map's Robot for a URDF, through the robot file `robot_init` writes."""
    text = impact_map.robot_init(urdf)
    name = os.path.basename(urdf)
    # the robot file names the URDF by its file name; it is written elsewhere, so point at it
    text = text.replace(f'urdf = "{name}"', f"urdf = {json.dumps(os.path.abspath(urdf))}", 1)
    path = os.path.join(tmp, name + ".toml")
    with open(path, "w") as f:
        f.write(text)
    return impact_map.Robot.from_file(path), text


def sample(robot, rng):
    q = []
    for lo, hi in zip(robot.lower, robot.upper):
        if math.isfinite(lo) and math.isfinite(hi):
            q.append(rng.uniform(lo, hi))
        else:
            q.append(rng.uniform(-math.pi, math.pi))
    return np.array(q)


def rel(a, b):
    scale = float(np.max(np.abs(b))) if b.size else 0.0
    err = float(np.max(np.abs(a - b))) if b.size else 0.0
    return err / scale if scale > 1e-9 else err


def compare(urdf, robot, configs, rng):
    model = pin.buildModelFromUrdf(urdf)
    # impact_map's standard gravity (Gaz et al.'s model code); Pinocchio's default is 9.81
    model.gravity.linear = np.array([0.0, 0.0, -9.80665])
    data = model.createData()
    names = robot.joint_names
    nv = len(names)
    if model.nv != nv:
        raise RuntimeError(f"Pinocchio has nv = {model.nv}, impact_map {nv}")
    iq, iv, nq2 = [], [], []
    for n in names:
        jid = model.getJointId(n)
        j = model.joints[jid]
        iq.append(j.idx_q)
        iv.append(j.idx_v)
        nq2.append(j.nq == 2)
    iv = np.array(iv)
    frame = model.getFrameId(robot.contact_frame)
    r = robot.contact_radius
    worst = {"M": 0.0, "g": 0.0, "h": 0.0, "J": 0.0}
    for _ in range(configs):
        q = sample(robot, rng)
        qd = rng.uniform(-1, 1, nv)
        pq = pin.neutral(model)
        pv = np.zeros(model.nv)
        for k in range(nv):
            if nq2[k]:
                pq[iq[k]], pq[iq[k] + 1] = math.cos(q[k]), math.sin(q[k])
            else:
                pq[iq[k]] = q[k]
            pv[iv[k]] = qd[k]
        m = pin.crba(model, data, pq)
        m = np.triu(m) + np.triu(m, 1).T
        g = pin.computeGeneralizedGravity(model, data, pq)
        h = pin.rnea(model, data, pq, pv, np.zeros(model.nv))
        pin.framesForwardKinematics(model, data, pq)
        jac = pin.computeFrameJacobian(model, data, pq, frame, pin.LOCAL_WORLD_ALIGNED)
        o = data.oMf[frame].translation
        z = data.oMf[frame].rotation[:, 2]
        p = o - r * z - r * np.array([0.0, 0.0, 1.0])
        d = p - o
        skew = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
        jp = jac[:3] - skew @ jac[3:]
        sel = np.ix_(iv, iv)
        worst["M"] = max(worst["M"], rel(robot.mass_matrix(q), m[sel]))
        worst["g"] = max(worst["g"], rel(robot.gravity(q), g[iv]))
        worst["h"] = max(worst["h"], rel(robot.bias(q, qd), h[iv]))
        worst["J"] = max(worst["J"], rel(robot.contact_jacobian(q, [0, 0, 1]), jp[:, iv]))
    return worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default=default_robots_dir())
    ap.add_argument("--configs", type=int, default=20)
    ap.add_argument("--tolerance", type=float, default=1e-12)
    ap.add_argument("--json")
    a = ap.parse_args()
    if not a.robots or not os.path.isdir(a.robots):
        print("urdf_corpus: no example-robot-data robots directory (pip install example-robot-data)")
        return 2
    files = sorted(
        os.path.join(d, f) for d, _, fs in os.walk(a.robots) for f in fs if f.endswith(".urdf")
    )
    rng = np.random.default_rng(1)
    rows, failures = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for urdf in files:
            rel_name = os.path.relpath(urdf, a.robots)
            row = {"file": rel_name}
            try:
                robot, text = robot_from_urdf(urdf, tmp)
            except (ValueError, OSError) as e:
                msg = str(e).replace(a.robots + os.sep, "")
                row.update(loaded=False, why=msg.splitlines()[0] if msg else repr(e))
                if len(msg.splitlines()) > 1:
                    row["problems"] = msg.splitlines()[1:]
                rows.append(row)
                print(f"REFUSED {rel_name}: {row['why']}")
                for line in row.get("problems", [])[:5]:
                    print(f"        {line}")
                continue
            row.update(loaded=True, nv=robot.nv, warnings=len(robot.load_warnings))
            try:
                row["errors"] = compare(urdf, robot, a.configs, rng)
            except Exception as e:  # Pinocchio refusing what we load is a finding, not a crash
                row["errors"] = None
                row["pinocchio"] = str(e).splitlines()[0]
            rows.append(row)
            e = row["errors"]
            if e is None:
                print(f"LOADED  {rel_name}: nv {robot.nv}; Pinocchio: {row['pinocchio']}")
                failures.append(f"{rel_name}: Pinocchio could not compare ({row['pinocchio']})")
                continue
            worst = max(e.values())
            print(
                f"LOADED  {rel_name}: nv {robot.nv}, max rel err M {e['M']:.1e} g {e['g']:.1e} "
                f"h {e['h']:.1e} J {e['J']:.1e}"
            )
            if not worst <= a.tolerance:
                failures.append(f"{rel_name}: max relative error {worst:.2e} > {a.tolerance:g}")
            if os.path.basename(urdf) == "talos_full_v2.urdf":
                # the robot file robot_init wrote must drive predict unchanged
                # moving the contact point down (J_N qdot < 0), so the map applies
                q = sample(robot, rng)
                jn = robot.contact_jacobian(q, [0, 0, 1])[2]
                qd = -0.5 * jn / np.linalg.norm(jn)
                pred = robot.predict(q, qd)
                vn = float(pred.contact_velocity_plus[2])
                print(f"        robot_init's file: predict gives {pred.outcome}, v_N+ = {vn:.2e} m/s")
                if pred.outcome != "impact" or not np.all(np.isfinite(pred.qdot_plus)) or vn < -1e-9:
                    failures.append("talos_full_v2.urdf: robot_init's file does not predict an impact")
    loaded = [r for r in rows if r["loaded"]]
    frac = len(loaded) / len(rows) if rows else 0.0
    print(f"\n{len(loaded)} of {len(rows)} URDFs load ({100 * frac:.0f} %)")
    for r in rows:
        if not r["loaded"]:
            print(f"  refused: {r['why']}")
            for line in r.get("problems", []):
                print(f"      {line}")
    if frac < 0.9:
        failures.append(f"only {100 * frac:.0f} % load (at least 90 % must)")
    if not any(r["loaded"] and r["file"].endswith("bolt.urdf") for r in rows):
        failures.append("bolt.urdf does not load")
    if not any(r["loaded"] and r["file"].endswith("talos_full_v2.urdf") for r in rows):
        failures.append("talos_full_v2.urdf does not load")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    for f in failures:
        print(f"FAIL {f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
