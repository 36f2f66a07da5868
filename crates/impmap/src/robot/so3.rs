//! The rotation group SO(3): the hat map, the exponential and the logarithm (spec §8).
//!
//! Rotations are plain `3×3` matrices `R` with `RᵀR = I`, `det R = 1`. A rotation vector
//! `φ ∈ R³` \[rad\] is the axis scaled by the angle; `exp([φ]ₓ)` is Rodrigues' formula and
//! `log(R)^∨` its inverse with `|φ| ≤ π`. Both are written for full precision at every angle:
//! near the identity the logarithm uses `atan2` of the skew part rather than `acos` of the
//! trace (which loses half the digits there), and near `π` it recovers the axis from the
//! symmetric part.

use crate::{Matrix, Vector};

/// The skew-symmetric matrix `[v]ₓ` with `[v]ₓ u = v × u`.
#[inline]
#[must_use]
pub fn hat(v: &Vector<3>) -> Matrix<3, 3> {
    Matrix::<3, 3>::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

/// `exp([φ]ₓ)` for the rotation vector `φ` \[rad\]: the rotation by `|φ|` about `φ/|φ|`.
#[must_use]
pub fn exp(phi: &Vector<3>) -> Matrix<3, 3> {
    let t2 = phi.norm_squared();
    // a = sin t / t, b = (1 − cos t)/t², by their series below 1e-4 rad (error < 1e-18).
    let (a, b) = if t2 < 1e-8 {
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        let t = t2.sqrt();
        let (s, c) = t.sin_cos();
        (s / t, (1.0 - c) / t2)
    };
    let k = hat(phi);
    Matrix::<3, 3>::identity() + k * a + k * k * b
}

/// `log(R)^∨`: the rotation vector `φ` \[rad\], `|φ| ≤ π`, with `exp([φ]ₓ) = R`, for a rotation
/// matrix `r`. At exactly `π` the sign of the axis is a choice (both are valid).
#[must_use]
pub fn log(r: &Matrix<3, 3>) -> Vector<3> {
    // v = (R − Rᵀ)^∨ / 2 = sin θ · axis,  c = (tr R − 1)/2 = cos θ.
    let v = Vector::<3>::new(
        0.5 * (r[(2, 1)] - r[(1, 2)]),
        0.5 * (r[(0, 2)] - r[(2, 0)]),
        0.5 * (r[(1, 0)] - r[(0, 1)]),
    );
    let c = 0.5 * (r[(0, 0)] + r[(1, 1)] + r[(2, 2)] - 1.0);
    let s = v.norm();
    let theta = s.atan2(c);
    if c > -0.99 {
        // θ < ~172°: the skew part alone is well conditioned; θ / sin θ by its series near 0.
        let scale = if s < 1e-8 { 1.0 + s * s / 6.0 } else { theta / s };
        return v * scale;
    }
    // Near π: R + Rᵀ − 2c I = 2 (1 − c) a aᵀ gives the axis from its largest column; the skew
    // part fixes the sign.
    let sym = (r + r.transpose()) * 0.5 - Matrix::<3, 3>::identity() * c;
    let mut best = 0;
    for i in 1..3 {
        if sym[(i, i)] > sym[(best, best)] {
            best = i;
        }
    }
    let col = Vector::<3>::new(sym[(0, best)], sym[(1, best)], sym[(2, best)]);
    let mut axis = col / col.norm();
    if axis.dot(&v) < 0.0 {
        axis = -axis;
    }
    axis * theta
}

/// `Rz(angle)`: the rotation by `angle` \[rad\] about the z axis.
#[must_use]
pub fn rot_z(angle: f64) -> Matrix<3, 3> {
    let (s, c) = angle.sin_cos();
    Matrix::<3, 3>::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The URDF convention for `rpy = (r, p, y)` \[rad\]: `Rz(y) Ry(p) Rx(r)` (fixed axes x, then y,
/// then z).
#[must_use]
pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Matrix<3, 3> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix::<3, 3>::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// `max |RᵀR − I|`: how far `r` is from orthonormal (0 for an exact rotation).
#[must_use]
pub fn orthonormality_error(r: &Matrix<3, 3>) -> f64 {
    (r.transpose() * r - Matrix::<3, 3>::identity()).amax()
}
