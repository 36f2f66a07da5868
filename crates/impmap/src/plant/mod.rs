//! Simulated robot plant: rigid-body dynamics of the FUM SCARA's planar part, joint friction,
//! motor torque limits, and the robot's own joint position controller (spec §4–§5).
//!
//! In the paper's hardware experiment (spec §5) the admittance law produces joint position
//! commands and the robot's position controller follows them; its tracking error is what
//! keeps LDMM's measured error above zero. This module simulates that last stage:
//!
//! ```text
//! (θ_cmd, θ̇_cmd, θ̈_cmd) ──► PositionController ──τ──► saturation ──► plant ODE ──► (θ, θ̇)
//!      every control tick      (held between ticks)                  (k solver steps)
//! ```
//!
//! | item | what |
//! | --- | --- |
//! | [`PlantParams`] | the model: link lengths, link inertias, joint drives (friction, limits) |
//! | [`mass_matrix`], [`coriolis`], [`bias_torque`], [`friction_torque`] | terms of `M θ̈ + C θ̇ + τ_f = τ` |
//! | [`forward_dynamics`], [`inverse_dynamics`], [`rnea`], [`kinetic_energy`] | the algorithms |
//! | [`HeldTorque`] | the plant as an [`OdeSystem`](crate::integrate::OdeSystem) with a held torque |
//! | [`PositionController`] | PD + model-based feedforward ([`PositionLaw`], [`PositionGains`]) |
//! | [`RobotSim`] | plant state + position controller, one control period per step; or the ideal plant |
//! | [`ChainPlant`] | the same for any URDF chain: CRBA/RNEA dynamics, drives, effort limits, computed-torque position control |
//! | [`ExternalLoad`], [`NoExternalLoad`] | a joint torque from outside (e.g. `Jᵀ F` of a hand), per solver stage, for [`RobotSim::step_with_load`] |
//!
//! # Frames and units
//!
//! The base frame is that of [`crate::robot::PlanarArm`]: x along link 1 at `θ = 0`, y in the
//! horizontal plane, z up along the (parallel, vertical) joint axes; angles counter-clockwise
//! about z, `θ₂` relative to link 1. Gravity is along −z and does no work in the plane, so it
//! does not appear. SI units: rad, rad/s, rad/s², N·m, kg, kg·m², m, s. The state is
//! [`PhaseState<2>`](crate::integrate::PhaseState) with `pos = θ`, `vel = θ̇`.
//!
//! # Assumed parameters of the FUM SCARA ([`PlantParams::fum_scara`])
//!
//! The paper gives only `l₁ = 0.4 m` and `l₂ = 0.3 m`. The rest are plausible values for a
//! laboratory SCARA of this size, chosen so that the dynamics are of the right order rather
//! than to match the real robot:
//!
//! - **Link 1**: an aluminium arm modelled as a uniform rod of 4.0 kg over 0.4 m, plus 3.0 kg
//!   at the elbow for the joint-2 motor and gearbox. Total 7.0 kg, centre of mass at
//!   `r₁ = 2/7 ≈ 0.286 m`, inertia about it `≈ 0.122 kg·m²`.
//! - **Link 2**: a rod of 2.0 kg over 0.3 m plus 1.5 kg at the tip for the z-axis (ball screw),
//!   wrist motor and force sensor. Total 3.5 kg, `r₂ ≈ 0.214 m`, inertia `≈ 0.0343 kg·m²`.
//!   Links are built with [`LinkInertia::rod_with_tip_mass`].
//! - **Reflected rotor inertia** ("armature"): 0.05 and 0.02 kg·m², about what a 100–200 W
//!   servo behind a 50:1–100:1 harmonic drive reflects; added to the diagonal of `M` only (the
//!   gyroscopic coupling of the joint-2 rotor riding on link 1 is neglected).
//! - **Friction**: viscous 0.4 and 0.2 N·m·s/rad, Coulomb 0.5 and 0.3 N·m — small next to the
//!   ≈ 10 N·m an operator's 20 N push produces at the tip.
//! - **Coulomb smoothing** `v_ε = 0.01 rad/s`: `τ_c tanh(θ̇/v_ε)` reaches 76 % of `τ_c` at
//!   `v_ε`. The slope `τ_c/v_ε` is at most 50 N·m·s/rad, a time constant of a few ms against
//!   the rotor-plus-link inertia — smooth enough for explicit solvers at a 0.1 ms step,
//!   sharp enough that the friction is Coulomb-like at the joint speeds of a push
//!   (0.1–1 rad/s). There is no stiction.
//! - **Torque limits**: 40 N·m on joint 1, 20 N·m on joint 2 (tens of N·m after the gearbox).
//!
//! With these, `M(θ₀)` at the equilibrium `θ₀ = (0, π/2)` is about
//! `[[1.498, 0.195], [0.195, 0.215]] kg·m²`.
//!
//! # The position controller
//!
//! The default [`PositionLaw::ComputedTorque`]:
//! `τ = M̂(θ)(θ̈_cmd + ω_n²(θ_cmd − θ) + 2ζω_n(θ̇_cmd − θ̇)) + Ĉ(θ, θ̇) θ̇ + τ̂_f(θ̇)`,
//! evaluated at every control tick (1 kHz by default) and held over the period. With a
//! perfect model the only tracking error left comes from holding the torque over the period:
//! the reference's acceleration drifts during the period (an error falling as `1/ω_n²`),
//! and at velocity reversals the friction compensation, computed at the sampled velocity,
//! is briefly wrong by up to `τ_c` because the smoothed Coulomb term switches within a few
//! periods (an impulse whose error falls only as `1/ω_n`). Raising the gains therefore
//! always shrinks the error — 2–4× per doubling of `ω_n` — and it is exactly zero only for
//! the ideal plant ([`PlantKind::Ideal`]). [`PositionLaw::PdFeedforward`] feeds forward along the command, and
//! [`PositionLaw::Pd`] has no feedforward (the arm then lags by about `θ̈_cmd/ω_n²`). The
//! default gains are `ω_n = 50 rad/s`, `ζ = 1`.
//!
//! ```
//! use impmap::plant::{JointCommand, PlantParams, PositionController, RobotSim, SimTiming};
//! use impmap::integrate::PhaseState;
//! use impmap::Vector;
//!
//! let params = PlantParams::fum_scara();
//! let controller = PositionController::new(params, Default::default())?;
//! let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
//! let mut robot = RobotSim::new(params, controller, SimTiming::default(), PhaseState::new(q0, Vector::zeros()))?;
//! // 1 kHz control, 10 plant steps of 0.1 ms each per call.
//! let target = q0 + Vector::<2>::new(0.01, 0.0);
//! for _ in 0..1000 {
//!     robot.step(&JointCommand::hold(target))?;
//! }
//! assert!((robot.state().pos - target).amax() < 1e-4);
//! # Ok::<(), impmap::Error>(())
//! ```

mod chain_plant;
mod dynamics;
mod position_control;
mod robot_sim;

pub use chain_plant::{ChainCommand, ChainDrive, ChainPlant, ChainPlantConfig};
pub use dynamics::{
    bias_torque, coriolis, forward_dynamics, friction_torque, inverse_dynamics, kinetic_energy, mass_matrix,
    rnea, saturate_torque, JointDrive, LinkInertia, PlantParams,
};
pub use position_control::{
    JointCommand, PositionController, PositionControllerConfig, PositionGains, PositionLaw,
};
pub use robot_sim::{
    ExternalLoad, HeldTorque, JointMeasurement, NoExternalLoad, PlantKind, RobotSim, RobotSimConfig,
    SimTiming, PERIOD_RATIO_TOL,
};
