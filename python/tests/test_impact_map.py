"""Tests of the Python package against the Rust library (through the `impact-map` CLI, whose JSON
prints every float exactly), physical invariants, batch = loop, errors and panic safety.

The CLI binary: $IMPACT_MAP_CLI (CI sets it; the test fails if it is set and missing), else
target/{release,debug}/impact-map of the checkout; tests that need it are skipped only when
neither exists and the variable is unset.
"""

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import impact_map as im

REPO = pathlib.Path(__file__).resolve().parents[2]
ASSETS = REPO / "assets"
READY = np.array([0.0, 0.0, 0.0, -1.571, 0.0, 1.571, 0.785])


def cli_path():
    env = os.environ.get("IMPACT_MAP_CLI")
    if env:
        assert pathlib.Path(env).is_file(), f"IMPACT_MAP_CLI={env} does not exist"
        return env
    for profile in ("release", "debug"):
        p = REPO / "target" / profile / "impact-map"
        if p.is_file():
            return str(p)
    return None


@pytest.fixture(scope="module")
def cli():
    p = cli_path()
    if p is None:
        pytest.skip("no impact-map binary (build it, or set IMPACT_MAP_CLI)")

    def run(*args):
        out = subprocess.run([p, *args], capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, out.stderr
        return out.stdout

    return run


@pytest.fixture(scope="module")
def panda():
    return im.Robot.panda()


def random_states(robot, n, seed):
    """Configurations inside the limits and velocities that move the sphere down."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower, robot.upper
    q = lo + (hi - lo) * rng.uniform(0.2, 0.8, size=(n, robot.nv))
    qd = rng.normal(0.0, 0.5, size=(n, robot.nv))
    return q, qd


# ---- against the Rust library -----------------------------------------------------------------


def test_predict_equals_the_rust_library(cli, panda):
    cases = json.loads((ASSETS / "cases" / "panda_forward.json").read_text())
    rust = json.loads(cli("predict", "--cases", str(ASSETS / "cases" / "panda_forward.json")))
    assert len(rust) == len(cases) == 2
    for case, r in zip(cases, rust):
        p = panda.predict(case["q"], case["qdot"], mu=case.get("mu", 0.3))
        np.testing.assert_allclose(p.qdot_plus, r["qdot_plus"], rtol=1e-12, atol=1e-15)
        assert p.impulse_normal == pytest.approx(r["impulse_normal"], rel=1e-12)
        np.testing.assert_allclose(p.impulse_tangential, r["impulse_tangential"], atol=1e-15)
        np.testing.assert_allclose(p.jacobian_normal, r["jacobian_normal"], atol=1e-15)
        np.testing.assert_allclose(p.mass_matrix, r["mass_matrix_used"], rtol=1e-12, atol=1e-15)
        assert p.friction_mode == r["friction_mode"]
        assert p.delassus == pytest.approx(r["delassus"], rel=1e-12)


BALL = {
    "mass": 0.5,
    "inertia": [[2e-4, 0, 0], [0, 2e-4, 0], [0, 0, 2e-4]],
    "com": [0.55, 0.01, 0.3],
    "linear_velocity": [0.0, 0.0, 0.05],
}


def test_two_body_predict_equals_the_rust_library(cli, panda, tmp_path):
    q = [0.0, 0.0, 0.0, -1.571, 0.0, 1.571, 0.785]
    qd = [0.0, 0.3, 0.0, 0.3, 0.0, -0.2, 0.0]
    cases = tmp_path / "ball.json"
    cases.write_text(json.dumps([{"q": q, "qdot": qd, "object": BALL}]))
    (r,) = json.loads(cli("predict", "--cases", str(cases)))
    p = panda.predict(q, qd, object=BALL)
    np.testing.assert_allclose(p.qdot_plus, r["qdot_plus"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(
        p.object_linear_velocity_plus, r["object_linear_velocity_plus"], rtol=1e-12, atol=1e-15
    )
    np.testing.assert_allclose(
        p.object_angular_velocity_plus, r["object_angular_velocity_plus"], rtol=1e-12, atol=1e-15
    )
    # the ball receives minus the robot's impulse: m (v+ - v-) = -Lambda
    impulse = p.impulse_normal * np.array([0.0, 0.0, 1.0]) + p.impulse_tangential
    np.testing.assert_allclose(
        BALL["mass"] * (p.object_linear_velocity_plus - BALL["linear_velocity"]),
        -impulse,
        atol=1e-15,
    )
    assert panda.predict(q, qd).object_linear_velocity_plus is None
    batch = panda.predict(np.array([q, q]), np.array([qd, qd]), object=BALL)
    np.testing.assert_array_equal(batch.object_linear_velocity_plus[1], p.object_linear_velocity_plus)
    assert panda.predict(np.array([q]), np.array([qd])).object_linear_velocity_plus is None
    # numpy arrays in the dict are read as the CLI reads JSON lists
    as_numpy = {k: np.asarray(v) if isinstance(v, list) else v for k, v in BALL.items()}
    np.testing.assert_array_equal(panda.predict(q, qd, object=as_numpy).qdot_plus, p.qdot_plus)
    still = panda.predict(q, qd, object={"kinematic": True, "com": [0.5, 0.0, 0.3]})
    np.testing.assert_array_equal(still.qdot_plus, panda.predict(q, qd).qdot_plus)
    for bad, needle in [
        ({**BALL, "mass": -1.0}, "mass"),
        ({**BALL, "inertia": [[1, 0], [0, 1]]}, "inertia"),
        ({**BALL, "spin": 1.0}, "spin"),
        ({"kinematic": True, "com": [0, 0, 0], "mass": 1.0}, "kinematic"),
        ([1, 2, 3], "dict"),
    ]:
        with pytest.raises(ValueError, match=needle):
            panda.predict(q, qd, object=bad)


def test_model_equals_the_rust_library(cli, panda):
    q = "0.1,-0.3,0.2,-1.9,0.1,1.7,0.6"
    qd = "0.2,0.1,-0.3,0.4,0.0,-0.2,0.1"
    rust = json.loads(cli("model", "--q", q, "--qdot", qd))
    qv = np.array([float(x) for x in q.split(",")])
    qdv = np.array([float(x) for x in qd.split(",")])
    np.testing.assert_allclose(panda.mass_matrix(qv), rust["mass_matrix"], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(panda.gravity(qv), rust["gravity_torque"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(panda.bias(qv, qdv), rust["bias_torque"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(panda.b_theta, rust["motor_inertia_theta"], rtol=1e-15)
    assert panda.joint_names == rust["joints"]


def test_simulate_equals_the_rust_library(cli):
    rust = json.loads(cli("simulate", "planar_rrr_30deg", "--json"))
    s = im.simulate("planar_rrr_30deg")["summary"]
    assert s["contact_time"] == pytest.approx(rust["contact_time"], rel=1e-12)
    np.testing.assert_allclose(s["gross_qdot_plus"], rust["gross_qdot_plus"], rtol=1e-12)
    for v in ("link", "rho", "theta"):
        np.testing.assert_allclose(
            s["predicted_qdot_plus"][v], rust["predicted_qdot_plus"][v], rtol=1e-12
        )
        np.testing.assert_allclose(s["abs_error_deg_s"][v], rust["abs_error_deg_s"][v], rtol=1e-9)


def test_analyze_equals_the_rust_library(cli, tmp_path):
    csv = tmp_path / "type01.csv"
    cli("simulate", "panda_type01", "--out", str(csv))
    rust = json.loads(cli("analyze", str(csv), "--json"))
    py = im.analyze_csv(csv)
    assert py["impact_index"] == rust["impact_index"]
    assert py["impact_time"] == pytest.approx(rust["impact_time"], rel=1e-12)
    np.testing.assert_allclose(py["qdot_minus"], rust["qdot_minus"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(py["fitted_qdot_plus"], rust["fitted_qdot_plus"], rtol=1e-12)
    for a, b in zip(py["predictions"], rust["predictions"]):
        np.testing.assert_allclose(a["qdot_plus"], b["qdot_plus"], rtol=1e-12, atol=1e-15)


# ---- invariants, batches ----------------------------------------------------------------------


@pytest.mark.parametrize("inertia", ["link", "rho", "theta"])
@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_normal_velocity_after_the_impact_is_zero(panda, inertia, mu):
    """Eq (14): J_N qdot+ = 0 for an inelastic impact, whatever the friction."""
    q, qd = random_states(panda, 200, seed=7)
    b = panda.predict(q, qd, inertia=inertia, mu=mu)
    hit = b.impact
    assert hit.sum() > 20
    for i in np.flatnonzero(hit):
        jn = panda.contact_jacobian(q[i])[2]
        assert abs(jn @ b.qdot_plus[i]) < 1e-12 * max(1.0, np.abs(qd[i]).max())


def test_batch_equals_loop_bit_for_bit(panda):
    q, qd = random_states(panda, 300, seed=3)
    for law in ("paper", "coulomb"):
        b = panda.predict(q, qd, mu=0.3, friction_law=law)
        assert len(b) == 300
        for i in range(300):
            p = panda.predict(q[i], qd[i], mu=0.3, friction_law=law)
            assert np.array_equal(p.qdot_plus, b.qdot_plus[i])
            assert p.impulse_normal == b.impulse_normal[i]
            assert np.array_equal(p.impulse_tangential, b.impulse_tangential[i])
            assert p.friction_mode == b.friction_mode[i]
            assert p.outcome == b.outcome[i]


def test_no_impact_leaves_the_velocity(panda):
    q = READY
    up = np.linalg.lstsq(panda.contact_jacobian(q), [0.0, 0.0, 0.2], rcond=None)[0]
    p = panda.predict(q, up)
    assert p.outcome == "no_impact"
    assert np.array_equal(p.qdot_plus, up)
    assert p.impulse_normal == 0.0


def test_prediction_matrices_are_consistent(panda):
    q, qd = random_states(panda, 1, seed=11)
    p = panda.predict(q[0], qd[0], inertia="theta", mu=0.0)
    m = panda.mass_matrix(q[0])
    np.testing.assert_allclose(p.mass_matrix, m + np.diag(panda.b_theta), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(m, m.T, atol=1e-14)
    np.testing.assert_allclose(p.jacobian_normal[0], panda.contact_jacobian(q[0])[2], atol=1e-15)
    # forward dynamics inverts the RNEA: M qddot + h = tau
    tau = np.linspace(-2.0, 2.0, panda.nv)
    qdd = panda.forward_dynamics(q[0], qd[0], tau)
    np.testing.assert_allclose(m @ qdd + panda.bias(q[0], qd[0]), tau, atol=1e-9)


def test_actuator_parameters_follow_eq5(panda):
    np.testing.assert_allclose(panda.b_theta, panda.b_rho / (1.0 + panda.K_T), rtol=1e-14)
    assert panda.nv == 7 and len(panda.joint_names) == 7
    assert np.all(panda.K > 0) and np.all(panda.lower < panda.upper)


def test_robot_from_file_is_the_embedded_panda(panda):
    r = im.Robot.from_file(ASSETS / "panda.toml")
    assert r.name == panda.name
    np.testing.assert_array_equal(r.mass_matrix(READY), panda.mass_matrix(READY))


# ---- simulation and analysis round trip -------------------------------------------------------


def test_analyze_round_trip_of_a_simulated_recording(panda):
    sim = im.simulate("panda_type01")
    s = sim["summary"]
    a = im.analyze(sim["t"], sim["q"], qdot=sim["qdot"], tau=sim["tau"], robot=panda)
    assert abs(a["impact_time"] - s["contact_time"]) < 0.005
    # the detected ante-impact and fitted post-impact velocities are the simulator's own
    assert np.abs(np.degrees(a["qdot_minus"] - s["qdot_minus"])).max() < 1.0
    assert np.abs(np.degrees(a["fitted_qdot_plus"] - s["gross_qdot_plus"])).max() < 1.0
    assert a["abs_error_deg_s"].shape == (6, 7)
    assert a["variants"][2] == "theta mu=0.3"


def test_simulate_recording_shapes_and_settings():
    sim = im.simulate("planar_rrr_30deg", duration=0.45, record_hz=500.0)
    n = len(sim["t"])
    assert sim["q"].shape == (n, 3) and sim["fn"].shape == (n,)
    assert abs(np.diff(sim["t"]).mean() - 1 / 500) < 1e-9
    assert sim["summary"] is not None
    sc = im.Scenario.load("planar_rrr_30deg")
    assert sc.settings["record_hz"] != 500.0  # the override did not change the scenario


def test_simulate_takes_the_multirate_window_by_name():
    # SimSettings::frozen_steps: 4 base steps by default, 1 the scheme before 2026-12-21; both converged
    # (tests/simulator.rs: 0.0047 % and 0.0008 % of the jump from the 4x finer reference on this scenario;
    # between the two, 3.9e-5 of the jump)
    assert im.Scenario.load("planar_rrr_30deg").settings["frozen_steps"] == 4
    a = im.simulate("planar_rrr_30deg")["summary"]
    b = im.simulate("planar_rrr_30deg", frozen_steps=1)["summary"]
    jump = np.linalg.norm(np.subtract(a["gross_qdot_plus"], a["qdot_minus"]))
    change = np.linalg.norm(np.subtract(a["gross_qdot_plus"], b["gross_qdot_plus"])) / jump
    assert 0.0 < change < 1.2e-4, change  # measured 3.9e-5 of the jump
    with pytest.raises(ValueError, match="frozen_steps"):
        im.simulate("planar_rrr_30deg", frozen_steps=0)


def test_rigid_model_8_keeps_the_normal_velocity_zero():
    sim = im.simulate("planar_rrr_30deg", rigid="theta")
    assert abs(sim["impact"]["normal_velocity_plus"]) < 1e-12
    assert sim["q"].shape == (len(sim["t"]), 3)


def test_rapier_reports():
    r = im.rapier("panda_type01", duration=0.45)
    assert len(r["reports"]) >= 1
    rep = r["reports"][0]
    assert rep["qdot_minus"].shape == (7,)
    assert set(rep["abs_error_deg_s"]) == {"link", "rho", "theta"}


def test_campaign_tables_have_the_paper_beside():
    c = im.campaign(types=[1, 5], reps=1, seed=1)
    assert list(c["types"]) == [1, 5]
    assert c["qdot_minus_deg_s"].shape == (2, 7)
    assert c["paper"]["qdot_minus_deg_s"].shape == (2, 7)
    # the paper's columns are Table III as transcribed in assets/paper/tables_iii_iv.json
    table = json.loads((ASSETS / "paper" / "tables_iii_iv.json").read_text())["table_iii"]
    for row, ty in enumerate(c["types"]):
        np.testing.assert_array_equal(c["paper"]["qdot_minus_deg_s"][row], table[str(ty)]["qdot_minus"])
        np.testing.assert_array_equal(
            c["paper"]["gross_qdot_plus_deg_s"][row], table[str(ty)]["gross_qdot_plus"]
        )
    # one repetition with the campaign's noise and variations: its detected ante-impact
    # velocity lies near Table III's (the scenarios aim at it; 4.1 deg/s measured on J4 of type 1)
    assert np.abs(c["qdot_minus_deg_s"] - c["paper"]["qdot_minus_deg_s"]).max() < 12.0
    assert c["failed_runs"] == []
    assert c["error_deg_s"]["theta_mu03"].shape == (2, 7)


# ---- errors -----------------------------------------------------------------------------------


def test_shape_and_type_errors(panda):
    with pytest.raises(ValueError, match="q has 6 entries, the model has 7 joints"):
        panda.predict(READY[:6], np.zeros(6))
    with pytest.raises(ValueError, match="shape"):
        panda.predict(READY, np.zeros((2, 7)))
    with pytest.raises(ValueError, match="dimensions"):
        panda.predict(np.zeros((2, 2, 7)), np.zeros((2, 2, 7)))
    with pytest.raises(ValueError, match="columns"):
        panda.predict(np.zeros((3, 6)), np.zeros((3, 6)))
    with pytest.raises(ValueError, match="not finite"):
        panda.predict([0, 0, 0, np.nan, 0, 0, 0], np.zeros(7))
    with pytest.raises(ValueError, match="row 2"):
        q = np.tile(READY, (4, 1))
        q[2, 3] = np.inf
        panda.predict(q, np.zeros((4, 7)))
    with pytest.raises(TypeError, match="qdot_minus"):
        panda.predict(READY, "fast")
    with pytest.raises(ValueError, match="q has 3 entries, the model has 7 joints"):
        panda.mass_matrix(np.zeros(3))
    with pytest.raises(ValueError, match="normal"):
        panda.predict(READY, np.zeros(7), normal=(0, 0, 0))


def test_unknown_variants_and_settings(panda):
    with pytest.raises(ValueError, match="inertia"):
        panda.predict(READY, np.zeros(7), inertia="motor")
    with pytest.raises(ValueError, match="friction_law"):
        panda.predict(READY, np.zeros(7), friction_law="viscous")
    with pytest.raises(ValueError, match="mu"):
        panda.predict(READY, np.zeros(7), mu=-0.5)
    with pytest.raises(ValueError, match="unknown setting"):
        im.simulate("planar_rrr_30deg", timestep=1e-4)
    with pytest.raises(ValueError, match="max_speed"):
        im.simulate("planar_rrr_30deg", max_speed=float("nan"))
    with pytest.raises(ValueError, match="rigid"):
        im.simulate("planar_rrr_30deg", rigid="soft")
    with pytest.raises(ValueError, match="contact"):
        im.rapier("planar_rrr_30deg", contact="springy")


def test_missing_files_raise_file_not_found():
    with pytest.raises(FileNotFoundError, match="no such scenario file"):
        im.simulate("no_such_scenario.toml")
    with pytest.raises(FileNotFoundError):
        im.Robot.from_file("/nonexistent/robot.toml")
    with pytest.raises(FileNotFoundError):
        im.analyze_csv("/nonexistent/recording.csv")


def test_long_runs_are_refused_up_front():
    with pytest.raises(ValueError, match="steps"):
        im.simulate("planar_rrr_30deg", duration=1e12)
    with pytest.raises(ValueError, match="duration"):
        im.simulate("planar_rrr_30deg", duration=-1.0)
    with pytest.raises(ValueError, match="steps"):
        im.rapier("planar_rrr_30deg", duration=1e12)


def test_bad_recordings(panda):
    t = np.arange(100) * 1e-3
    with pytest.raises(ValueError, match="as many as t"):
        im.analyze(t, np.zeros((99, 7)))
    t2 = t.copy()
    t2[50] = t2[49]
    with pytest.raises(ValueError, match="does not increase"):
        im.analyze(t2, np.zeros((100, 7)))
    with pytest.raises(ValueError, match="q4"):
        q = np.zeros((100, 7))
        q[10, 3] = np.nan
        im.analyze(t, q)
    with pytest.raises(ValueError, match="joints"):
        im.analyze(t, np.zeros((100, 3)), robot=panda)


def test_a_bad_campaign_is_refused():
    with pytest.raises(ValueError, match="types"):
        im.campaign(types=[11], reps=1)
    with pytest.raises(ValueError, match="rep"):
        im.campaign(types=[1], reps=0)


# ---- panic safety -----------------------------------------------------------------------------


def test_a_panic_cannot_take_python_down():
    """A panic in the extension becomes a Python exception (PyO3's PanicException), in the calling
    thread or in a worker thread with the GIL released; the interpreter goes on. Run in a child
    interpreter, so that even an abort would fail this test rather than the suite."""
    code = (
        "import impact_map._native as n, impact_map as im\n"
        "for f in (n._internal_panic_for_tests, n._internal_panic_in_thread_for_tests):\n"
        "    try:\n"
        "        f()\n"
        "    except BaseException as e:\n"
        "        assert 'deliberate panic' in str(e), e\n"
        "    else:\n"
        "        raise SystemExit('no exception')\n"
        "print(im.Robot.panda().predict([0,0,0,-1.571,0,1.571,0.785],[0,0.3,0,0.3,0,-0.2,0]).outcome)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("impact")


# ---- identification (issue 17) ----------------------------------------------------------------


def test_identify_equals_the_rust_library(cli, tmp_path):
    """The same recordings through `impact-map identify --json` and through analyze_csv + identify."""
    out = tmp_path / "campaign"
    rec = tmp_path / "recordings"
    cli("campaign", "--types", "1,5,9", "--reps", "2", "--out", str(out), "--recordings", str(rec))
    files = sorted(rec.glob("*.csv"))
    assert len(files) == 6
    out = json.loads(cli("identify", *map(str, files), "--bootstrap", "30", "--json"))
    rust = out["identification"]
    used = [f for f in files if str(f) not in out["skipped"]]
    rows = [im.analyze_csv(f, mu=[0.3]) for f in used]
    py = im.identify(
        np.array([r["q"] for r in rows]),
        np.array([r["qdot_minus"] for r in rows]),
        np.array([r["fitted_qdot_plus"] for r in rows]),
        bootstrap=30,
        groups=[f.stem.rsplit("_rep", 1)[0] for f in used],  # as the CLI groups typeNN_repR.csv
    )
    for a, b in zip(py["estimates"], rust["estimates"]):
        assert a["name"] == b["name"]
        assert a["value"] == pytest.approx(b["value"], rel=1e-12)
        assert a["determined"] == b["determined"]
        if b["interval_95"] is not None:
            np.testing.assert_allclose(a["interval_95"], b["interval_95"], rtol=1e-12)
    assert py["identifiability"]["verdict"] == rust["identifiability"]["verdict"]


def test_identify_recovers_a_campaigns_torque_gain():
    """A world simulated by the rigid model (8) with K_T = 6 (the Panda's 3 x 2) and plate mu 0.2; the
    identification starts from its fixed start (K_T = 0, i.e. M + B_rho, and mu = 0.1) and must find
    both (K_T within 10 %: the Sec. IV pipeline biases it by -0.9 ... -3.9 %; Model A data need the
    restitution too, see tests/identify.rs)."""
    c = im.campaign(reps=2, seed=3, plate_mu=0.2, kt_factor=2.0, model="rigid")
    id_ = im.identify(**c["impacts"], bootstrap=50)
    kt, mu = id_["estimates"]
    assert kt["name"] == "K_T" and mu["name"] == "mu"
    assert kt["start"] == 0.0 and mu["start"] == 0.1
    assert abs(kt["value"] - 6.0) < 0.6 and abs(mu["value"] - 0.2) < 0.03


def test_identify_calibrated_by_simulation():
    """The same kind of campaign (rigid model, K_T = 6, plate mu 0.2), calibrated by simulating its
    experiments (groups 'type N' give the types and repetitions) in the rigid model: the world's K_T
    and mu come back, the calibration's start is the map's fit, and the calibrated K_T is closer to the
    truth than the map's (the pipeline's bias removed; tests/identify.rs checks Model A)."""
    c = im.campaign(reps=2, seed=3, plate_mu=0.2, kt_factor=2.0, model="rigid")
    id_ = im.identify(**c["impacts"], bootstrap=50, calibrate="rigid", simulations=1)
    cal = id_["calibration"]
    kt, mu = cal["estimates"]
    assert kt["name"] == "K_T" and mu["name"] == "mu"
    assert kt["start"] == id_["estimates"][0]["value"]
    assert abs(kt["value"] - 6.0) < 0.6 and abs(mu["value"] - 0.2) < 0.03
    assert abs(kt["value"] - 6.0) < abs(kt["start"] - 6.0)
    assert cal["simulated_campaigns"] >= 5
    with pytest.raises(ValueError, match="calibrate"):
        im.identify(**c["impacts"], calibrate="stiff")


def test_identify_errors():
    q = np.zeros((3, 7))
    with pytest.raises(ValueError, match="params"):
        im.identify(q, q, q, params=["stiffness"])
    with pytest.raises(ValueError, match="one shape"):
        im.identify(q, q, np.zeros((2, 7)))
    with pytest.raises(ValueError, match="same inertia"):
        im.identify(q, q, q, params=["kt", "btheta-per-joint"])


def test_robot_init_equals_the_cli_and_loads(cli, tmp_path):
    urdf = ASSETS / "panda.urdf"
    text = im.robot_init(urdf)
    assert text == cli("robot", "init", str(urdf))
    assert "PLACEHOLDER" in text
    # beside the URDF's copy, the file loads as written and gives the embedded Panda's M
    (tmp_path / "panda.urdf").write_text(urdf.read_text())
    (tmp_path / "robot.toml").write_text(text)
    robot = im.Robot.from_file(tmp_path / "robot.toml")
    assert robot.nv == 7 and robot.load_warnings == []
    np.testing.assert_array_equal(robot.mass_matrix(READY), im.Robot.panda().mass_matrix(READY))
    with pytest.raises(ValueError, match="contact_frame 'nope' is not a link"):
        im.robot_init(urdf, contact_frame="nope")
