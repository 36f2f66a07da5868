//! The inertia of one rigid body, as a URDF's `<inertial>` element gives it, and the
//! combination of rigidly attached bodies (fixed and locked joints folded into the body they ride
//! on). Read by the chain model and used by the dynamics.

use crate::{Matrix, Vector};

/// The inertia of one rigid body: `mass` \[kg\], centre of mass `com` \[m\] and inertia `inertia`
/// about the centre of mass [kg·m²], both in the body's frame (the child frame of its joint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyInertia {
    /// Mass \[kg\], `≥ 0`.
    pub mass: f64,
    /// Centre of mass in the body frame \[m\].
    pub com: Vector<3>,
    /// Inertia about the centre of mass, body axes, symmetric positive semi-definite [kg·m²].
    pub inertia: Matrix<3, 3>,
}

impl BodyInertia {
    /// No mass at all.
    pub const ZERO: BodyInertia = BodyInertia {
        mass: 0.0,
        com: Vector::<3>::new(0.0, 0.0, 0.0),
        inertia: Matrix::<3, 3>::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// The inertia of `other` (expressed in a frame placed at `(p, r)` in this body's frame)
    /// added to this one: masses add, centres of mass average, inertias add with the
    /// parallel-axis theorem.
    #[must_use]
    pub fn combined(&self, other: &BodyInertia, p: &Vector<3>, r: &Matrix<3, 3>) -> BodyInertia {
        let oc = p + r * other.com;
        let oi = r * other.inertia * r.transpose();
        let m = self.mass + other.mass;
        if m == 0.0 {
            return BodyInertia {
                mass: 0.0,
                com: self.com,
                inertia: self.inertia + oi,
            };
        }
        let c = (self.com * self.mass + oc * other.mass) / m;
        BodyInertia {
            mass: m,
            com: c,
            inertia: self.inertia
                + parallel_axis(self.mass, &(self.com - c))
                + oi
                + parallel_axis(other.mass, &(oc - c)),
        }
    }
}

/// The parallel-axis term `m (|d|² I − d dᵀ)`: what a point mass `m` at offset `d` [m] adds to
/// an inertia [kg·m²].
#[inline]
pub(super) fn parallel_axis(mass: f64, d: &Vector<3>) -> Matrix<3, 3> {
    (Matrix::<3, 3>::identity() * d.norm_squared() - d * d.transpose()) * mass
}
