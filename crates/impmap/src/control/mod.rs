//! Real-time admittance control: measured force in, joint position commands out.
//!
//! This is the loop of the paper's experiment (spec §5, fig. 3): a force/torque sensor at the
//! end-effector, a joint-space admittance law turning the force into a joint displacement
//! `θₑ` added to the equilibrium `θ₀`, and the robot's own joint position controller
//! following `θ = θ₀ + θₑ`. The controller is that middle block, shaped like a loop (as
//! ruckig's), and split as Pinocchio's `Model`/`Data`:
//!
//! - a [`ControllerModel`], built once by [`ControllerModel::new`] (joint modes) or
//!   [`ControllerModel::with_inverse_kinematics`] (any mode, CIC included), which validates
//!   everything and is immutable afterwards: configuration, law, and the robot (owned,
//!   borrowed as `&R` or shared as an `Arc`);
//! - a [`ControllerState`] per running controller ([`ControllerModel::initial_state`]): every
//!   per-cycle buffer — command, task state, kinematics, clock, the [`sensor`] pipeline's
//!   filter and bias, the [`GainBlend`] and the braking hold ([`BrakeState`]) — open to
//!   inspection and put back at rest by [`ControllerModel::reset`];
//! - [`ControllerModel::update`]`(&mut state, &input, &mut output)` every cycle. One model
//!   drives any number of states.
//!
//! [`Controller`] pairs one model with one state for the common case:
//! [`Controller::new`], then [`Controller::update`]`(&input, &mut output)`. The command limits
//! and the braking of a held command are the [`Limiter`]; the gain blend is the [`GainBlend`].
//!
//! # One cycle
//!
//! 1. Check the [`Input`]: a finite `dt` in `(0, max_dt]` (remembered as the last accepted
//!    cycle time) and, if given, a finite `q_measured` (used only for
//!    [`Output::tracking_error`]).
//! 2. Advance a running gain blend (see [`Controller::set_gains`]).
//! 3. Process the raw wrench through the [`sensor`] pipeline: bias (tare) → tool gravity
//!    compensation (six-axis, at the command's tip rotation) → range check → rotation to the
//!    base frame (fixed, or through the [`wrench::SensorMount`] at the tip's rotation) →
//!    low-pass → dead-band → axis selection.
//! 4. Integrate the admittance model over `dt` with that force held (zero-order hold), with the
//!    configured [`Solver`](crate::integrate::Solver) (default ode3) and `substeps`:
//!    - [`Mode::Joint`]`(method)` integrates the joint law [`JointLaw`](crate::law::JointLaw)
//!      of SMM, CCT or LDMM in `(θ, θ̇)`;
//!    - [`Mode::Cic`] integrates Cartesian impedance [`CicLaw`](crate::law::CicLaw) in
//!      `(Xₑ, Ẋₑ)` (on SE(3) for 6-D pose tasks, [`CicTask`](crate::law::CicTask)) and maps
//!      the result to joints by inverse kinematics ([`ik::InverseKinematics`], the one
//!      capability only this mode asks for: closed form for the planar arm,
//!      [`ik::DampedLeastSquares`] seeded with the last command for any chain) on the
//!      equilibrium's branch, `θ̇ = J⁺ Ẋ`, `θ̈ = J⁺ (Ẍ − J̇ θ̇)` (`J⁺ = J⁻¹` for a square `J`,
//!      the minimum-norm `Jᵀ(JJᵀ)⁻¹` for a redundant arm).
//!
//!    The task is whatever the robot's [`SerialChain`](crate::robot::SerialChain) says: planar,
//!    position or a 6-D pose (position and rotation, wrench `[f; m]` at the tip in base axes).
//!    A redundant arm (`N > M`) needs null-space gains in the joint modes
//!    ([`ControllerConfig::nullspace`], spec §9); LDMM's task motion stays exactly CIC's.
//! 5. Saturate joint velocity and acceleration ([`Limits`]).
//! 6. Write `q_cmd`, `qd_cmd`, `qdd_cmd` and the [`Status`] flags into the [`Output`].
//!
//! Whatever goes wrong inside a cycle — a NaN or out-of-range wrench, a NaN measurement,
//! a bad `dt`, a step that would reach the singularity stop threshold, an unreachable CIC
//! target, inverse kinematics that does not converge — the cycle *holds* the last safe command and reports a `HELD_*` flag:
//!
//! - without [`Limits::max_acceleration`], the command stops at once (zero velocity and
//!   acceleration from one cycle to the next, whatever the speed before);
//! - with it, a moving command brakes at that limit, `v ← v − sign(v)·min(|v|, a_max·dt)` per
//!   joint with the position advanced by the trapezoid rule, over the cycle's `dt` or the last
//!   accepted one when `dt` itself is bad; [`Status::ACCELERATION_LIMITED`] is set until it is
//!   at rest, and then it stays still.
//!
//! The admittance model follows the held command (position and velocity), so the next good
//! cycle continues from there without a jump. The singularity takes precedence over the
//! acceleration limit: where braking would enter the stop band or cross the singularity onto
//! the other elbow branch, the command stops at once, so it never does either; releasing the
//! push lets it recover. Before the stop threshold, [`Status::SINGULARITY_WARNING`] reports
//! the approach.
//!
//! # Real-time use
//!
//! Build the controller (and any new gains for [`Controller::set_gains`]) outside the control
//! thread: construction validates and allocates. [`ControllerModel::initial_state`],
//! [`Controller::update`],
//! [`Controller::set_gains`], [`Controller::reset`] and [`Controller::tare`] (and their
//! [`ControllerModel`] and [`ControllerState`] forms) then allocate nothing, take no lock,
//! do no I/O and never panic on data; everything lives on the stack or inside the model and
//! the state. One update of the 2-DOF arm costs a few hundred nanoseconds; one of the 7-joint
//! Panda's pose task with null space and six-axis sensing about 3 µs on an idle machine
//! (BENCHMARKS.md §12).
//!
//! ```
//! use impmap::control::{Controller, ControllerConfig, Input, Mode, Output, SensorConfig};
//! use impmap::mapping::Method;
//! use impmap::robot::PlanarArm;
//! use impmap::{CartesianGains, Vector};
//!
//! // Table 2 of the paper; push along −y only (axis selection keeps base axis 1).
//! let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2])?;
//! let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
//! let mut cfg = ControllerConfig::new(PlanarArm::fum_scara(), Mode::Joint(Method::Ldmm), gains, q0);
//! cfg.sensor = SensorConfig { cutoff_hz: Some(20.0), ..SensorConfig::default() }.with_only_axis(1);
//! let mut ctrl = Controller::new(cfg)?;
//!
//! let mut out = ctrl.rest_output();
//! for _ in 0..1000 {
//!     let wrench = Vector::<2>::new(0.3, -10.0); // from the sensor driver [N]
//!     let status = ctrl.update(&Input::new(wrench, 1e-3), &mut out);
//!     assert!(!status.is_held());
//!     // send out.q_cmd (and out.qd_cmd, out.qdd_cmd as feedforward) to the robot
//! }
//! assert!(out.x_cmd[1] < 0.3 && (out.x_cmd[0] - 0.4).abs() < 1e-9); // moved along −y only
//! # Ok::<(), impmap::Error>(())
//! ```
//!
//! Design helpers for the gains (allocating; call them before the loop) are in [`design`].

mod blend;
mod controller;
pub mod design;
pub mod ik;
mod limiter;
pub mod sensor;
mod status;
pub mod wrench;

pub use blend::{GainBlend, BLEND_SNAP_TOL};
pub use controller::{
    Controller, ControllerConfig, ControllerModel, ControllerState, Input, Mode, Output,
    DEFAULT_GAIN_TIME_CONSTANT, DEFAULT_MAX_DT, DEFAULT_SINGULARITY_WARNING, IK_CHECK_TOL, MAX_SUBSTEPS,
};
pub use design::damping_from_ratio;
pub use ik::{DampedLeastSquares, Elbow, IkError, InverseKinematics, NoInverseKinematics};
pub use limiter::{BrakeState, Limiter, Limits};
pub use sensor::{ForcePipeline, Rejection, SensorConfig};
pub use status::Status;
