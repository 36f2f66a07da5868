"""Type stubs of the compiled module (``impmap._impmap``); import ``impmap`` instead.

Shapes: ``N`` joints, ``M`` task dimension (2 planar, 3 position, 6 pose), ``n`` states of a
batch. Every array argument is float64 (a list or tuple of numbers is accepted too); every
array result is a new C-contiguous float64 array.
"""

import os
from typing import Any, Literal, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
ArrayLike = Union[FloatArray, Sequence[float], Sequence[Sequence[float]]]
MethodName = Literal["smm", "cct", "ldmm", "SMM", "CCT", "LDMM"]

class ImpmapValueError(ValueError):
    """An invalid input to impmap."""

class ShapeError(ImpmapValueError):
    """A wrong shape, dtype or type; the message names the argument and the expected shape."""

class NonFiniteError(ImpmapValueError):
    """An input array holds a NaN or an infinity."""

class GainError(ImpmapValueError):
    """Cartesian gains that fail validation; the CLI's message."""

class ScenarioError(ImpmapValueError):
    """A scenario that cannot be read or is invalid; file, line and key in the message."""

class ScenarioWarning(UserWarning):
    """A warning of the scenario preflight (what the CLI prints as ``warning: ...``)."""

class UrdfError(ImpmapValueError):
    """A URDF that cannot be read, or whose chain is refused."""

class ImpmapRuntimeError(RuntimeError):
    """A computation on valid inputs failed."""

class SingularityError(ImpmapRuntimeError):
    """The Jacobian or the joint-space mass matrix is singular at this state."""

class Kinematics:
    """Kinematics at one state (``Robot.kinematics``)."""

    @property
    def x(self) -> FloatArray:
        """Task vector X(θ) ``(M,)`` [m]; for a pose task the tip position ``(3,)`` [m]."""
    @property
    def rotation(self) -> Optional[FloatArray]:
        """``base_R_tip`` ``(3, 3)`` for a pose task, else ``None``."""
    @property
    def j(self) -> FloatArray:
        """Jacobian ``(M, N)`` [m/rad]; pose task: linear rows, then angular (LOCAL_WORLD_ALIGNED)."""
    @property
    def j_dot(self) -> FloatArray:
        """dJ/dt ``(M, N)``."""
    @property
    def k_g(self) -> FloatArray:
        """Geometric stiffness ∂(Jᵀw)/∂θ ``(N, N)`` [N·m/rad]; row = torque, column = joint."""
    @property
    def singularity_measure(self) -> float:
        """Normalised distance from a singularity (``|sin θ₂|`` for the 2R arm)."""

class Robot:
    """A serial robot with exact X, J, J̇, K_g."""

    @staticmethod
    def from_urdf(
        path: Union[str, os.PathLike[str]],
        tip: str,
        base: Optional[str] = None,
        lock: Optional[Mapping[str, float]] = None,
        task: Literal["pose", "position"] = "pose",
        reference: Optional[ArrayLike] = None,
    ) -> "Robot":
        """The chain of a URDF file from ``base`` (default: root) to ``tip``; ``lock`` holds joints
        [rad or m]; ``task`` 6-D pose or 3-D position; ``reference`` (N,) where the singularity
        measure is 1."""
    @property
    def dof(self) -> int:
        """Number of joints N."""
    @property
    def task_dim(self) -> int:
        """Task dimension M."""
    @property
    def joint_names(self) -> list[str]:
        """Moving joints, base to tip."""
    def kinematics(
        self,
        q: ArrayLike,
        qd: Optional[ArrayLike] = None,
        wrench: Optional[ArrayLike] = None,
    ) -> Kinematics:
        """At one state: q ``(N,)`` [rad or m], qd ``(N,)`` [rad/s], wrench ``(M,)`` [N, N·m]."""
    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """Joint-space mass matrix M(θ) ``(N, N)`` [kg·m²] (URDF chains only)."""
    def nonlinear_effects(
        self, q: ArrayLike, qd: ArrayLike, gravity: Optional[ArrayLike] = None
    ) -> FloatArray:
        """C(θ, θ̇)θ̇ + g(θ) ``(N,)`` [N·m]; gravity ``(3,)`` [m/s²], default (0, 0, −9.81)."""

class PlanarArm(Robot):
    """Planar arm of 1 to 7 revolute joints; task = tip position (x, y) [m]."""

    def __init__(self, link_lengths: ArrayLike) -> None: ...
    @property
    def link_lengths(self) -> FloatArray:
        """Link lengths ``(N,)`` [m]."""

def fum_scara() -> PlanarArm:
    """The FUM SCARA's planar part: l₁ = 0.4 m, l₂ = 0.3 m."""

class CartesianGains:
    """Validated Cartesian impedance (M_x SPD, D_x and K_x SPSD); each ``(M,)`` diagonal or
    ``(M, M)`` [kg, N·s/m, N/m]."""

    def __init__(self, mass: ArrayLike, damping: ArrayLike, stiffness: ArrayLike) -> None: ...
    @property
    def dim(self) -> int: ...
    @property
    def mass(self) -> FloatArray:
        """M_x ``(M, M)`` [kg]."""
    @property
    def damping(self) -> FloatArray:
        """D_x ``(M, M)`` [N·s/m]."""
    @property
    def stiffness(self) -> FloatArray:
        """K_x ``(M, M)`` [N/m]."""

class CartesianImpedance:
    """A computed Cartesian impedance; ``(M, M)`` or ``(n, M, M)`` arrays."""

    @property
    def mass(self) -> FloatArray: ...
    @property
    def damping(self) -> FloatArray: ...
    @property
    def stiffness(self) -> FloatArray: ...

class JointImpedance:
    """M_θ, D_θ ``(N, N)``; K_θ ``(N, N)`` (SMM, CCT) or K'_θ = JᵀK_x ``(N, M)`` (LDMM);
    a leading ``n`` axis for a batch."""

    @property
    def mass(self) -> FloatArray:
        """M_θ = JᵀM_xJ [kg·m²]."""
    @property
    def damping(self) -> FloatArray:
        """D_θ [N·m·s/rad]."""
    @property
    def stiffness(self) -> FloatArray:
        """K_θ [N·m/rad] or LDMM's K'_θ [N]."""
    @property
    def method(self) -> Literal["smm", "cct", "ldmm"]: ...
    @property
    def stiffness_kind(self) -> Literal["joint", "quasi"]: ...
    def __iter__(self) -> Any: ...

def damping_from_ratio(mass: ArrayLike, stiffness: ArrayLike, zeta: float) -> FloatArray:
    """D_x ``(M, M)`` [N·s/m] giving every mode the damping ratio ``zeta``."""

def map_to_joint(
    method: MethodName,
    robot: Robot,
    q: ArrayLike,
    qd: Optional[ArrayLike],
    wrench: Optional[ArrayLike],
    gains: CartesianGains,
) -> JointImpedance:
    """Cartesian → joint: q, qd ``(N,)`` or ``(n, N)``; wrench ``(M,)`` or ``(n, M)``."""

def map_to_cartesian(
    method: MethodName,
    robot: Robot,
    q: ArrayLike,
    qd: Optional[ArrayLike],
    wrench: Optional[ArrayLike],
    joint: Union[JointImpedance, tuple[ArrayLike, ArrayLike, ArrayLike]],
) -> CartesianImpedance:
    """Joint → Cartesian for a square task (N = M)."""

class ModelSeries:
    """One joint model's time series (``k`` samples, up to its failure)."""

    @property
    def method(self) -> Literal["smm", "cct", "ldmm"]: ...
    @property
    def t(self) -> FloatArray:
        """``(k,)`` [s]."""
    @property
    def q(self) -> FloatArray:
        """``(k, N)`` [rad]."""
    @property
    def qd(self) -> FloatArray:
        """``(k, N)`` [rad/s]."""
    @property
    def x(self) -> FloatArray:
        """``(k, M)`` [m]."""
    @property
    def error(self) -> FloatArray:
        """X − X_CIC ``(k, M)`` [m]."""
    @property
    def singularity(self) -> FloatArray:
        """``(k,)``."""
    @property
    def mass(self) -> FloatArray:
        """M_θ ``(k, N, N)``."""
    @property
    def damping(self) -> FloatArray:
        """D_θ ``(k, N, N)``."""
    @property
    def stiffness(self) -> FloatArray:
        """K_θ ``(k, N, N)`` or LDMM's K'_θ ``(k, N, M)``."""
    @property
    def failure(self) -> Optional[dict[str, Any]]:
        """``None`` or ``{"time": s, "reason": str}``."""

class SimResult:
    """What ``simulate`` returns."""

    @property
    def name(self) -> str: ...
    @property
    def t(self) -> FloatArray:
        """``(k,)`` [s]."""
    @property
    def force(self) -> FloatArray:
        """``(k, M)`` [N]."""
    @property
    def cic_x(self) -> FloatArray:
        """CIC position ``(k, M)`` [m]."""
    @property
    def models(self) -> dict[str, ModelSeries]:
        """By label: ``"SMM"``, ``"CCT"``, ``"LDMM"``."""
    @property
    def summary(self) -> dict[str, Any]:
        """Exactly the ``summary.json`` dict."""
    @property
    def scenario_toml(self) -> str: ...
    @property
    def header(self) -> list[str]:
        """The columns of timeseries.csv, in order."""
    @property
    def dataframe(self) -> Any:
        """A pandas DataFrame with ``simulate(..., dataframe=True)``, else ``None``."""
    def to_dataframe(self) -> Any:
        """The time series as a pandas DataFrame (timeseries.csv's columns)."""

def simulate(
    scenario: Union[str, os.PathLike[str], Mapping[str, Any], None] = None,
    *,
    base_dir: Optional[Union[str, os.PathLike[str]]] = None,
    dataframe: bool = False,
    allow_unstable: bool = False,
) -> SimResult:
    """Runs a scenario file, a dict of its schema, or (``None``) the canonical scenario; the
    GIL is released while it runs."""

def canonical_scenario() -> str:
    """The canonical scenario's TOML text."""

class ControllerOutput:
    """One control cycle's result."""

    @property
    def q_cmd(self) -> FloatArray:
        """``(N,)`` [rad]."""
    @property
    def qd_cmd(self) -> FloatArray:
        """``(N,)`` [rad/s]."""
    @property
    def qdd_cmd(self) -> FloatArray:
        """``(N,)`` [rad/s²]."""
    @property
    def force(self) -> FloatArray:
        """Processed force ``(M,)`` [N], base frame."""
    @property
    def x_cmd(self) -> FloatArray:
        """X(q_cmd) ``(M,)`` [m]."""
    @property
    def singularity_measure(self) -> float: ...
    @property
    def tracking_error(self) -> Optional[FloatArray]: ...
    @property
    def status(self) -> int: ...
    @property
    def flags(self) -> list[str]: ...
    @property
    def held(self) -> bool: ...

class Controller:
    """The core's real-time admittance controller for the planar 2R arm."""

    STATUS_FLAGS: list[str]
    def __init__(
        self,
        robot: Robot,
        method: Literal["smm", "cct", "ldmm", "cic"],
        gains: CartesianGains,
        equilibrium: ArrayLike,
        *,
        solver: Literal["ode1", "ode2", "ode3", "ode4", "ode5"] = "ode3",
        substeps: int = 1,
        cutoff_hz: Optional[float] = None,
        keep_axes: Optional[tuple[bool, bool]] = None,
        bias: Optional[ArrayLike] = None,
        dead_band: Optional[ArrayLike] = None,
        max_force: Optional[float] = None,
        sensor_rotation: Optional[ArrayLike] = None,
        max_velocity: Optional[ArrayLike] = None,
        max_acceleration: Optional[ArrayLike] = None,
        singularity_threshold: Optional[float] = None,
        singularity_warning: Optional[float] = None,
        gain_time_constant: Optional[float] = None,
        max_dt: Optional[float] = None,
    ) -> None: ...
    def update(
        self, wrench: ArrayLike, dt: float, q_measured: Optional[ArrayLike] = None
    ) -> ControllerOutput:
        """One cycle: raw wrench ``(2,)`` [N], dt [s]."""
    def set_gains(self, gains: CartesianGains) -> None: ...
    def reset(self) -> None: ...
    def tare(self) -> Optional[FloatArray]: ...
    def rest_output(self) -> ControllerOutput: ...
    @property
    def time(self) -> float: ...
    @property
    def equilibrium(self) -> FloatArray: ...
    @property
    def equilibrium_task(self) -> FloatArray: ...

class ClosedLoop:
    """The planar closed loop: operator's hand, force sensor, controller, arm, CIC twin."""

    COLUMNS: list[str]
    def __init__(
        self,
        robot: Robot,
        method: Literal["smm", "cct", "ldmm", "cic"],
        gains: CartesianGains,
        equilibrium: ArrayLike,
        *,
        hand: dict[str, Any],
        sensor: Optional[dict[str, Any]] = None,
        control_period: float = 1e-3,
        solver: Literal["ode1", "ode2", "ode3", "ode4", "ode5"] = "ode3",
        substeps: int = 1,
        keep_axes: Optional[tuple[bool, bool]] = None,
        cutoff_hz: Optional[float] = None,
        max_velocity: Optional[ArrayLike] = None,
        max_acceleration: Optional[ArrayLike] = None,
    ) -> None: ...
    @staticmethod
    def from_experiment(
        path: Union[str, os.PathLike[str]], method: Literal["smm", "cct", "ldmm", "cic"]
    ) -> ClosedLoop: ...
    def step(self) -> Optional[dict[str, FloatArray]]:
        """One control cycle; its sample (each column one row), or None once stopped."""
    def run(self, n: int) -> dict[str, FloatArray]:
        """Up to ``n`` cycles; the columns of their samples."""
    def initial_sample(self) -> dict[str, FloatArray]: ...
    @property
    def cycles(self) -> int: ...
    @property
    def control_period(self) -> float: ...
    @property
    def held_cycles(self) -> int: ...
    @property
    def limited_cycles(self) -> int: ...
    @property
    def torque_saturated_periods(self) -> int: ...
    @property
    def failure(self) -> Optional[tuple[float, str]]: ...
