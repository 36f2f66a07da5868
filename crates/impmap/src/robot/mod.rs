//! Serial-chain kinematics: forward kinematics `X(θ)`, Jacobian `J = ∂X/∂θ`, its time
//! derivative `J̇`, and the geometric stiffness `K_g(θ, F) = ∂(Jᵀ F)/∂θ` (spec §1, §7).
//!
//! A robot is an immutable description implementing [`SerialChain`]; per-call results go into a
//! caller-owned [`KinematicState`]. `N` is the number of joints, `M` the task dimension. All
//! derivatives are exact (closed form or exact recursion over the manipulator Hessian
//! `∂J/∂θₖ`); finite differences appear only in tests, as the check.

mod chain;
mod dynamics;
mod ik;
mod inertia;
mod planar;
mod plane;
mod pose;
mod serial_chain;
pub mod so3;
#[cfg(feature = "urdf")]
mod urdf;

pub use chain::{
    sigma_min, sigma_min_above, sigma_min_above_with_factor, AnyChain, Chain, ChainSpec, JointKind,
    JointLimits, JointSpec, MAX_JOINTS, SINGULAR_RATIO,
};
pub use dynamics::GRAVITY;
pub use ik::{Elbow, IkError, InverseKinematics, NoInverseKinematics};
pub use inertia::BodyInertia;
pub use planar::{PlanarArm, PlanarPoseArm};
pub use plane::PlanarChain;
pub use pose::{Pose, TaskPose};
pub use serial_chain::{
    geometric_stiffness_from_hessian, jacobian_dot_from_hessian, KinematicState, SerialChain,
};
#[cfg(feature = "urdf")]
pub use urdf::{
    chain_from_urdf_file, chain_from_urdf_str, ChainSelection, UrdfError, MAX_URDF_DEPTH, MAX_URDF_LENGTH,
};
