"""impmap: Cartesian <-> joint impedance mapping (SMM, CCT, LDMM) backed by the Rust core.

Everything here is computed by the Rust library ``impmap`` (and the scenario code of the
``impmap`` command-line tool); this package only converts numpy arrays and errors.

Robots
    :class:`PlanarArm`, :func:`fum_scara`, :meth:`Robot.from_urdf` — ``robot.kinematics(q, qd,
    wrench)`` gives ``X`` (or the pose), ``J``, ``J̇``, ``K_g`` and the singularity measure;
    URDF chains also have ``mass_matrix(q)`` and ``nonlinear_effects(q, qd)``.
Gains
    :class:`CartesianGains` (validated like a scenario's ``[gains]``), :func:`damping_from_ratio`.
Mappings
    :func:`map_to_joint`, :func:`map_to_cartesian` — one state ``(N,)`` or a batch ``(n, N)``.
Simulation
    :func:`simulate` — a scenario file or dict, as ``impmap simulate`` runs it; the summary is
    the ``summary.json`` dict.
Control
    :class:`Controller` — ``update(wrench, dt)`` once per control cycle.
Closed loop
    :class:`ClosedLoop` — operator, sensor, controller, arm and CIC twin, the loop ``impmap
    experiment`` runs: ``step()`` one control cycle, ``run(n)`` many, records as numpy arrays.

Units are SI: m, rad, s, N, kg. Arrays are float64; results are C-contiguous.
"""

from ._impmap import (
    CartesianGains,
    CartesianImpedance,
    ClosedLoop,
    Controller,
    ControllerOutput,
    GainError,
    ImpmapRuntimeError,
    ImpmapValueError,
    JointImpedance,
    Kinematics,
    ModelSeries,
    NonFiniteError,
    PlanarArm,
    Robot,
    ScenarioError,
    ScenarioWarning,
    ShapeError,
    SimResult,
    SingularityError,
    UrdfError,
    __version__,
    canonical_scenario,
    damping_from_ratio,
    fum_scara,
    map_to_cartesian,
    map_to_joint,
    simulate,
)

__all__ = [
    "CartesianGains",
    "CartesianImpedance",
    "ClosedLoop",
    "Controller",
    "ControllerOutput",
    "GainError",
    "ImpmapRuntimeError",
    "ImpmapValueError",
    "JointImpedance",
    "Kinematics",
    "ModelSeries",
    "NonFiniteError",
    "PlanarArm",
    "Robot",
    "ScenarioError",
    "ScenarioWarning",
    "ShapeError",
    "SimResult",
    "SingularityError",
    "UrdfError",
    "__version__",
    "canonical_scenario",
    "damping_from_ratio",
    "fum_scara",
    "map_to_cartesian",
    "map_to_joint",
    "simulate",
]
