//! # impmap — impedance mapping between Cartesian and joint space
//!
//! Impedance control makes a robot behave like a mass–damper–spring `(M_x, D_x, K_x)` toward
//! the forces on its end-effector. Joint-level controllers need that behaviour in joint space.
//! This crate computes the three mappings of Mousavi Mohammadi, Akbarzadeh & Kardan (2017) —
//! Salisbury's (SMM), Chen & Kao's CCT and the large-displacement LDMM, which reproduces the
//! Cartesian law exactly far from equilibrium — integrates the resulting laws with Simulink's
//! fixed-step solvers, and compares them with the Cartesian reference.
//!
//! Layout, following the math reference's sections:
//!
//! | module | what |
//! | --- | --- |
//! | [`robot`] | kinematics `X`, `J`, `J̇`, `K_g` of serial chains ([`robot::PlanarArm`]) |
//! | [`gains`] | Cartesian gains and their validation |
//! | [`mapping`] | SMM, CCT, LDMM, Cartesian ↔ joint |
//! | [`law`] | CIC and the joint laws as ODE right-hand sides |
//! | [`integrate`] | fixed-step solvers `ode1` … `ode5` |
//! | [`force`] | force inputs: analytic pulses and sampled logs |
//! | [`sim`] | several models side by side, with error statistics against CIC |
//! | [`control`] | the real-time admittance controller: sensor processing, limits, gain blending |
//! | [`plant`] | simulated SCARA plant: rigid-body dynamics, friction, torque limits, joint position control, `RobotSim` |
//!
//! Units are SI throughout: metres, radians, seconds, newtons, kilograms.
//!
//! ```
//! use impmap::{robot::{PlanarArm, SerialChain}, mapping::{map_to_joint, Method}, CartesianImpedance, Vector};
//! let arm = PlanarArm::fum_scara();
//! let q = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
//! let kin = arm.kinematic_state(&q, &Vector::zeros(), &Vector::zeros());
//! let cart = CartesianImpedance::diagonal([10.0; 2], [100.0; 2], [100.0; 2]);
//! let joint = map_to_joint(Method::Smm, &kin, &cart);
//! assert!((joint.mass - joint.mass.transpose()).amax() < 1e-12);
//! ```

#![warn(missing_docs)]
// Unit annotations in docs are escaped (`\[N/m\]`), so every bracket that is not escaped is an
// intra-doc link and rustdoc checks it (`.ci/run` denies its warnings).

pub mod control;
pub mod error;
pub mod force;
pub mod gains;
pub mod integrate;
pub mod law;
mod linalg;
pub mod mapping;
pub mod plant;
pub mod robot;
pub mod sim;
pub mod simd;
mod small;

pub use error::{Error, FieldPath, GainProblem, Result};
pub use gains::{CartesianGains, CartesianImpedance};
pub use linalg::{Matrix, Vector};

/// The README's Rust examples, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeExamples;

/// The Rust examples of `docs/urdf.md` (a URDF chain's kinematics), run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../docs/urdf.md")]
struct UrdfDocExamples;

/// The Rust examples of `docs/controller.md` (the controller in a 1 kHz loop), run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../docs/controller.md")]
struct ControllerDocExamples;
