//! The arm's geometry for the page's drawing and dragging, from the core: the points of the arm
//! at a pose, and the equilibrium pose that puts the tip at a point (closed-form inverse
//! kinematics, on the elbow branch of the current pose).

use crate::state::{validate_robot, State, StateError};
use impmap::control::Elbow;
use impmap::Vector;

/// Base, elbow and tip \[m\] of the state's arm at `q_deg` \[deg\].
///
/// # Errors
/// On `robot` when the state's robot is invalid.
pub fn arm_points(state: &State, q_deg: [f64; 2]) -> Result<[[f64; 2]; 3], StateError> {
    let (_, arm) = validate_robot(state)?;
    let s = std::f64::consts::PI / 180.0;
    let p = arm.joint_positions(&Vector::<2>::new(q_deg[0] * s, q_deg[1] * s));
    Ok([p[0], p[1], p[2]])
}

/// The pose \[deg\] whose tip is at `x` \[m\], on the elbow branch of the state's equilibrium,
/// with `θ₁` unwrapped next to the current one; the tip of an unreachable point is pulled to the
/// nearest reachable radius.
///
/// # Errors
/// On `robot` when the state's robot is invalid, on `equilibrium_deg` when no pose results.
pub fn equilibrium_for_tip(state: &State, x: [f64; 2]) -> Result<[f64; 2], StateError> {
    let (_, arm) = validate_robot(state)?;
    let s = std::f64::consts::PI / 180.0;
    let q_now = Vector::<2>::new(state.equilibrium_deg[0] * s, state.equilibrium_deg[1] * s);
    let elbow = Elbow::of_angle(q_now[1]);
    let target = Vector::<2>::new(x[0], x[1]);
    let r = target.norm();
    // Keep a margin from both workspace boundaries (where the arm is singular).
    let (inner, outer) = (arm.inner_reach(), arm.reach());
    let margin = 1e-3 * outer;
    let clamped = r.clamp(inner + margin, outer - margin);
    let target = if r > 0.0 {
        target * (clamped / r)
    } else {
        Vector::<2>::new(clamped, 0.0)
    };
    let q = arm
        .inverse_kinematics_elbow(&target, elbow)
        .map_err(|e| StateError::new("equilibrium_deg", e.to_string()))?;
    let mut q1 = q[0] / s;
    let q2 = q[1] / s;
    while q1 - state.equilibrium_deg[0] > 180.0 {
        q1 -= 360.0;
    }
    while q1 - state.equilibrium_deg[0] < -180.0 {
        q1 += 360.0;
    }
    Ok([q1, q2])
}
