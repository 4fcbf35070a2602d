"""Type stubs of the native module ``impact_map._native`` (PyO3). Equations refer to Rey Arias et
al., "Refined post-impact velocity prediction for torque-controlled flexible-joint robots" (RA-L).

Arrays are float64 numpy arrays; array arguments accept anything ``numpy.asarray(x, dtype=float)``
accepts. Bad input raises ``ValueError`` (``FileNotFoundError`` for a missing file) with the message
the ``impact-map`` CLI prints; a wrong argument type raises ``TypeError``.
"""

import os
from typing import Any, Literal, Optional, Sequence, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Vec = npt.NDArray[np.float64]
Inertia = Literal["link", "rho", "theta"]
FrictionLaw = Literal["paper", "coulomb"]
PathLike = Union[str, "os.PathLike[str]"]

class Prediction:
    """One impact prediction, eqs (9)-(16)."""

    @property
    def outcome(self) -> Literal["impact", "no_impact"]:
        """'impact' (the map was applied) or 'no_impact' (J_N qdot- >= 0: qdot+ = qdot-)."""
    @property
    def qdot_plus(self) -> Vec:
        """Post-impact joint velocity qdot+ [rad/s], (nv,), eq (16)."""
    @property
    def impulse_normal(self) -> float:
        """Normal impulse Lambda_N >= 0 [N s], eq (15)."""
    @property
    def impulse_tangential(self) -> Vec:
        """Tangential impulse, world frame [N s], (3,), eq (10)."""
    @property
    def friction_mode(
        self,
    ) -> Literal["frictionless", "sliding", "sticking", "sliding_redirected", "no_tangential_motion"]:
        """Which tangential law applied."""
    @property
    def contact_point(self) -> Vec:
        """Contact point, world frame [m], (3,)."""
    @property
    def contact_velocity_minus(self) -> Vec:
        """Contact-point velocity before the impact, world frame [m/s], (3,)."""
    @property
    def contact_velocity_plus(self) -> Vec:
        """Contact-point velocity after the impact, world frame [m/s], (3,)."""
    @property
    def u_t(self) -> Vec:
        """u_T of eq (11), world frame, (3,) (zero when undefined or unused)."""
    @property
    def mass_matrix(self) -> Vec:
        """M_theta used [kg m^2], (nv, nv): M, M + B_rho or M + B_theta."""
    @property
    def jacobian_normal(self) -> Vec:
        """J_N = n^T J [m], (1, nv), eq (9)."""
    @property
    def jacobian_tangential(self) -> Vec:
        """J_T [m], (2, nv), rows along the tangent basis, eq (9)."""
    @property
    def jacobian_tilde(self) -> Vec:
        """J~_mu = J_N - mu u_T^T J_T [m], (1, nv), eq (13)."""
    @property
    def delassus(self) -> float:
        """J_N M_theta^-1 J~_mu^T [1/kg], eq (15)."""
    @property
    def object_linear_velocity_plus(self) -> Optional[Vec]:
        """The struck object's velocity after the impact, world [m/s]; None without an object."""
    @property
    def object_angular_velocity_plus(self) -> Optional[Vec]:
        """The struck object's angular velocity after, world [rad/s]; None without an object."""

class BatchPrediction:
    """Impact predictions of a batch, one row per state."""

    qdot_plus: Vec
    """Post-impact joint velocities [rad/s], (N, nv), eq (16)."""
    impulse_normal: Vec
    """Normal impulses [N s], (N,), eq (15)."""
    impulse_tangential: Vec
    """Tangential impulses, world frame [N s], (N, 3), eq (10)."""
    delassus: Vec
    """Delassus terms [1/kg], (N,)."""
    impact: npt.NDArray[np.bool_]
    """Whether the map was applied, (N,)."""
    friction_mode: list[str]
    """Tangential law per row."""
    outcome: list[str]
    """'impact' or 'no_impact' per row."""
    object_linear_velocity_plus: Optional[Vec]
    """The struck object's velocity after, world [m/s], (N, 3); None without an object."""
    object_angular_velocity_plus: Optional[Vec]
    """The struck object's angular velocity after, world [rad/s], (N, 3); None without one."""
    def __len__(self) -> int: ...

class Robot:
    """A robot: rigid model (URDF), series-elastic torque-controlled actuators (eqs 1-5) and the
    end-effector contact sphere."""

    @staticmethod
    def panda() -> Robot:
        """The Franka Emika Panda (Gaz et al. 2019 dynamics, the paper's Table I actuators)."""
    @staticmethod
    def planar_rrr() -> Robot:
        """The planar RRR arm of the paper's Section III."""
    @staticmethod
    def from_file(path: PathLike) -> Robot:
        """A robot file (TOML naming its URDF, resolved relative to the file)."""
    @property
    def load_warnings(self) -> list[str]:
        """What the URDF loader ignored or accepted with a caveat, one line each."""
    @property
    def name(self) -> str: ...
    @property
    def nv(self) -> int:
        """Number of joints."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def lower(self) -> Vec:
        """Lower position limits [rad]."""
    @property
    def upper(self) -> Vec:
        """Upper position limits [rad]."""
    @property
    def velocity_limit(self) -> Vec:
        """Velocity limits [rad/s]."""
    @property
    def effort_limit(self) -> Vec:
        """Effort limits [N m]."""
    @property
    def b_rho(self) -> Vec:
        """Motor inertias b_rho [kg m^2], eq (3)."""
    @property
    def b_theta(self) -> Vec:
        """Apparent motor inertias b_theta = b_rho / (1 + K_T) [kg m^2], eq (5)."""
    @property
    def K(self) -> Vec:
        """Joint stiffnesses [N m/rad], eq (1)."""
    @property
    def D(self) -> Vec:
        """Joint dampings [N m s/rad], eqs (2)-(3)."""
    @property
    def K_T(self) -> Vec:
        """Torque-loop gains [-], eq (4b)."""
    @property
    def torque_loop_hz(self) -> Vec:
        """Torque-loop rates [Hz]."""
    @property
    def contact_frame(self) -> str: ...
    @property
    def contact_radius(self) -> float:
        """End-effector sphere radius [m]."""
    def mass_matrix(self, q: ArrayLike) -> Vec:
        """M(q) [kg m^2], (nv, nv), by CRBA."""
    def gravity(self, q: ArrayLike) -> Vec:
        """g(q) [N m], (nv,)."""
    def bias(self, q: ArrayLike, qdot: ArrayLike) -> Vec:
        """h(q, qdot) = C(q, qdot) qdot + g(q) [N m], (nv,)."""
    def forward_dynamics(self, q: ArrayLike, qdot: ArrayLike, tau: ArrayLike) -> Vec:
        """qddot = M(q)^-1 (tau - h(q, qdot)) [rad/s^2], (nv,)."""
    def contact_jacobian(self, q: ArrayLike, normal: Optional[ArrayLike] = None) -> Vec:
        """Linear Jacobian (3, nv) [m] of the sphere's contact point for a surface of normal n;
        J_N = n^T J (eq 9)."""
    @overload
    def predict(
        self,
        q: Sequence[float] | Vec,
        qdot_minus: Sequence[float] | Vec,
        inertia: Inertia = "theta",
        mu: float = 0.3,
        restitution: float = 0.0,
        friction_law: FrictionLaw = "paper",
        normal: Optional[ArrayLike] = None,
        object: Optional[dict[str, Any]] = None,
    ) -> Prediction: ...
    @overload
    def predict(
        self,
        q: Sequence[Sequence[float]] | Vec,
        qdot_minus: Sequence[Sequence[float]] | Vec,
        inertia: Inertia = "theta",
        mu: float = 0.3,
        restitution: float = 0.0,
        friction_law: FrictionLaw = "paper",
        normal: Optional[ArrayLike] = None,
        object: Optional[dict[str, Any]] = None,
    ) -> BatchPrediction:
        """The refined impact map, eqs (9)-(16); (nv,) gives a Prediction, (N, nv) a
        BatchPrediction computed in parallel with the GIL released. `object`: the body struck,
        for the two-body map ({"mass", "inertia" (3x3, about the centre of mass, world axes),
        "com", "linear_velocity", "angular_velocity"} or {"kinematic": True, "com", ...})."""

class Scenario:
    """A scenario: robot, plate, controller, initial state, duration, simulator settings."""

    @staticmethod
    def load(path_or_name: PathLike) -> Scenario:
        """A scenario file (TOML) or an embedded scenario's name."""
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def duration(self) -> float:
        """Simulated duration [s]."""
    @property
    def robot(self) -> Robot: ...
    @property
    def mu(self) -> float:
        """The plate's friction coefficient."""
    @property
    def settings(self) -> dict[str, Any]:
        """The simulator settings, by the names `simulate(**settings)` takes."""

def robot_init(urdf: PathLike, contact_frame: str | None = None) -> str:
    """A robot file's text for a URDF: every moving joint with placeholder actuator values."""

def scenario_names() -> list[str]:
    """The embedded scenarios."""

def simulate(
    scenario: Union[Scenario, PathLike],
    duration: Optional[float] = None,
    rigid: Optional[Inertia] = None,
    **settings: Any,
) -> dict[str, Any]:
    """Simulate with Model A (eqs 1-6) or, with `rigid`, the rigid model (8). Keys: t (N,), q, qdot,
    theta, theta_dot, tau, tau_act, u (N, nv), fn, penetration (N,), contact_time, summary. The whole
    recording is returned (about 0.42 MB per simulated second for the Panda); the CLI's simulate --out
    streams long runs with flat memory."""

def rapier(
    scenario: Union[Scenario, PathLike],
    duration: Optional[float] = None,
    contact: Literal["rapier", "hunt-crossley"] = "rapier",
) -> dict[str, Any]:
    """The Rapier world: keys reports, contact_starts, failures and the recording."""

def analyze(
    t: ArrayLike,
    q: ArrayLike,
    qdot: Optional[ArrayLike] = None,
    tau: Optional[ArrayLike] = None,
    robot: Optional[Robot] = None,
    normal: Optional[ArrayLike] = None,
    mu: Sequence[float] = (0.3, 0.0),
) -> dict[str, Any]:
    """Sec. IV on one recorded impact: impact_index, impact_time, qdot_minus, fitted_qdot_plus,
    predictions, variants, abs_error_deg_s (variants, nv) of eq (17)."""

def analyze_csv(
    path: PathLike,
    robot: Optional[Robot] = None,
    normal: Optional[ArrayLike] = None,
    mu: Sequence[float] = (0.3, 0.0),
) -> dict[str, Any]:
    """`analyze` on a recording CSV (t, q1..qn, optional dq1..dqn, tau1..taun)."""

def campaign(
    types: Optional[Sequence[int]] = None,
    reps: int = 5,
    seed: int = 1,
    plate_mu: Optional[float] = None,
    kt_factor: float = 1.0,
    b_rho_factor: float = 1.0,
    model: Literal["flexible", "rigid"] = "flexible",
) -> dict[str, Any]:
    """The simulated campaign of Sec. IV beside the paper's Tables III/IV: types, repetitions,
    qdot_minus_deg_s, gross_qdot_plus_deg_s (T, 7), error_deg_s, paper, summaries, impacts
    (q, qdot_minus, qdot_plus: (K, 7), groups, for identify(**impacts)), impact_labels, failed_runs."""

def identify(
    q: ArrayLike,
    qdot_minus: ArrayLike,
    qdot_plus: ArrayLike,
    robot: Optional[Robot] = None,
    params: Sequence[Literal["kt", "btheta-per-joint", "mu", "restitution"]] = ("kt", "mu"),
    normal: Optional[ArrayLike] = None,
    bootstrap: int = 200,
    seed: int = 1,
    groups: Optional[Sequence[str]] = None,
    calibrate: Optional[Literal["flexible", "rigid"]] = None,
    types: Optional[Sequence[int]] = None,
    reps: Optional[int] = None,
    simulations: int = 3,
    calibration_seed: int = 1000001,
) -> dict[str, Any]:
    """The map's parameters from impacts (K, nv): least squares on eq (17)'s errors with analytic
    sensitivities; estimates with bootstrap 95 % intervals; identifiability (singular values,
    undetermined directions, corr(mu, K_T), verdict). With `calibrate` ('flexible' or 'rigid'): also
    `calibration`, the world's K_T and mu calibrated by simulating the experiments `types` x `reps`
    (default: the groups 'type N') in that model (indirect inference)."""
