"""impact_map: post-impact velocity prediction and simulation for torque-controlled
flexible-joint robots, after Rey Arias et al., "Refined post-impact velocity prediction for
torque-controlled flexible-joint robots" (RA-L).

The native core is the Rust crate ``impact-map``; this package is its Python face.

* ``Robot``: the rigid model, the actuators of eqs (1)-(5), the dynamics (M, g, h, forward
  dynamics, the contact Jacobian) and ``Robot.predict``, the refined impact map of eqs (9)-(16),
  for one state or a batch (N, nv) computed in parallel.
* ``simulate``: the flexible-joint simulator (Model A, eqs 1-6) or the rigid model (8).
* ``rapier``: the Rapier world and its impact reports.
* ``robot_init``: a robot file for a URDF, with placeholder actuator values.
* ``analyze`` / ``analyze_csv``: Sec. IV on a recorded impact, with the errors of eq (17).
* ``campaign``: the simulated campaign of Tables III/IV beside the paper's numbers.
* ``identify``: K_T (or per-joint b_theta), mu and restitution from recorded impacts, with
  bootstrap intervals and an identifiability report.

Bad input raises ``ValueError`` (or ``FileNotFoundError``) with the CLI's message.
"""

from ._native import (
    BatchPrediction,
    Prediction,
    Robot,
    Scenario,
    __version__,
    analyze,
    analyze_csv,
    campaign,
    identify,
    rapier,
    robot_init,
    scenario_names,
    simulate,
)

__all__ = [
    "BatchPrediction",
    "Prediction",
    "Robot",
    "Scenario",
    "__version__",
    "analyze",
    "analyze_csv",
    "campaign",
    "identify",
    "rapier",
    "robot_init",
    "scenario_names",
    "simulate",
]
