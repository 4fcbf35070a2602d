"""Bench of impact_map.Robot.predict from Python (not part of CI's pass/fail).

    .venv/bin/python python/bench/bench_predict.py            # ours only
    PIN=1 /tmp/pinvenv/bin/python python/bench/bench_predict.py  # plus Pinocchio's Python bindings
    (a throwaway venv: python3 -m venv /tmp/pinvenv && /tmp/pinvenv/bin/pip install pin ./python)

Pinocchio's side does the same steps in the same way a Python user would: crba + the contact
frame's Jacobian (getFrameJacobian, LOCAL_WORLD_ALIGNED) + numpy for J_N, M_theta and the solve of
eqs (15)-(16) (frictionless, M + B_theta), at the same contact point (the end-effector sphere's
point nearest the plate), on the same URDF. Medians of repeated timings. The two answers are
compared over 1000 states: an independent check of our predictor against Pinocchio's dynamics.
"""

import os
import pathlib
import statistics
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
N_BATCH = 100_000


def median_time(f, number, repeat=7):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            f()
        times.append((time.perf_counter() - t0) / number)
    return statistics.median(times)


def states(nv, n, seed=1):
    rng = np.random.default_rng(seed)
    q = np.array([0.0, 0.0, 0.0, -1.571, 0.0, 1.571, 0.785]) + rng.normal(0, 0.2, (n, nv))
    qd = rng.normal(0, 0.3, (n, nv))
    return q, qd


def bench_ours():
    import impact_map as im

    r = im.Robot.panda()
    q, qd = states(r.nv, N_BATCH)
    one = median_time(lambda: r.predict(q[0], qd[0], mu=0.0), 20000)
    one_mu = median_time(lambda: r.predict(q[0], qd[0], mu=0.3), 20000)
    batch = median_time(lambda: r.predict(q, qd, mu=0.0), 1, repeat=5)
    print(f"impact_map single predict (mu 0):   {one * 1e6:8.2f} us")
    print(f"impact_map single predict (mu 0.3): {one_mu * 1e6:8.2f} us")
    print(f"impact_map batch of {N_BATCH}: {batch * 1e3:8.2f} ms ({batch / N_BATCH * 1e6:.3f} us per state, {os.cpu_count()} threads)")
    return r, q, qd, one, batch


def bench_pinocchio(robot, q, qd):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(REPO / "assets" / "panda.urdf"))
    data = model.createData()
    frame = model.getFrameId(robot.contact_frame)
    b_theta = np.diag(robot.b_theta)
    n = np.array([0.0, 0.0, 1.0])

    def predict(qi, qdi):
        m = pin.crba(model, data, qi)
        m = np.triu(m) + np.triu(m, 1).T
        pin.computeJointJacobians(model, data, qi)
        pin.updateFramePlacements(model, data)  # data.oMf
        j6 = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
        # the sphere's lowest point: centre r behind the tip along the frame's -z, then -r n
        pose = data.oMf[frame]
        r = robot.contact_radius
        off = pose.rotation @ np.array([0.0, 0.0, -r]) - r * n
        jn = n @ (j6[:3] - pin.skew(off) @ j6[3:])
        if jn @ qdi >= 0.0:
            return qdi
        mt = m + b_theta
        y = np.linalg.solve(mt, jn)
        lam = -(jn @ qdi) / (jn @ y)
        return qdi + y * lam

    one = median_time(lambda: predict(q[0], qd[0]), 5000)
    t0 = time.perf_counter()
    for i in range(N_BATCH):
        predict(q[i], qd[i])
    loop = time.perf_counter() - t0
    print(f"pinocchio-python single (crba + getFrameJacobian + numpy solve): {one * 1e6:8.2f} us")
    print(f"pinocchio-python loop of {N_BATCH}: {loop * 1e3:8.1f} ms")
    return predict, one, loop


if __name__ == "__main__":
    robot, q, qd, one, batch = bench_ours()
    if os.environ.get("PIN"):
        predict, pin_one, pin_loop = bench_pinocchio(robot, q, qd)
        ours = robot.predict(q[:1000], qd[:1000], mu=0.0).qdot_plus
        theirs = np.array([predict(q[i], qd[i]) for i in range(1000)])
        print(f"single: ours {one * 1e6:.2f} us vs pinocchio-python {pin_one * 1e6:.2f} us; "
              f"batch: {pin_loop / batch:.0f}x faster than the pinocchio-python loop")
        print(f"max |ours - pinocchio| over 1000 states: {np.abs(ours - theirs).max():.3e} rad/s")
