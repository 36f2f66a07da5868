//! Joint command limits and the braking of a held command: the [`Limits`] configuration, the
//! [`Limiter`] that applies it, and the [`BrakeState`] a braking hold keeps between cycles.

use super::status::Status;
use crate::integrate::PhaseState;
use crate::Vector;

/// Joint command limits; each is off when `None`.
///
/// Both also shape a held cycle (see [`Controller::update`](super::Controller::update)): with
/// `max_acceleration` set, a hold brings a moving command to rest at that deceleration instead
/// of within one cycle; without it, a hold stops the command at once, whatever its speed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits<const N: usize> {
    /// Per joint `|θ̇_cmd| ≤ max_velocity` [rad/s], each `> 0`.
    pub max_velocity: Option<Vector<N>>,
    /// Per joint `|θ̇_cmd(k) − θ̇_cmd(k−1)| / dt ≤ max_acceleration` and
    /// `|θ̈_cmd| ≤ max_acceleration` [rad/s²], each `> 0`, on good and on held cycles alike.
    pub max_acceleration: Option<Vector<N>>,
}

/// The validated [`Limits`] of a controller model, applied to each cycle's command and to the
/// braking of a held one. Immutable; the braking's state is a [`BrakeState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limiter<const N: usize> {
    limits: Limits<N>,
}

/// What a braking hold remembers between cycles: the last accepted cycle time, over which a
/// held cycle with an invalid `dt` decelerates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeState {
    last_dt: f64,
}

impl BrakeState {
    /// A brake whose last accepted cycle time is `dt` \[s\] (a controller starts with its
    /// `max_dt`, never used: the command only moves after a good cycle).
    #[must_use]
    #[inline]
    pub fn new(dt: f64) -> Self {
        Self { last_dt: dt }
    }
    /// The last accepted cycle time \[s\].
    #[must_use]
    #[inline]
    pub fn last_dt(&self) -> f64 {
        self.last_dt
    }
    /// Records an accepted cycle time \[s\].
    #[inline]
    pub fn accept(&mut self, dt: f64) {
        self.last_dt = dt;
    }
}

fn check_positive_vector<const N: usize>(field: &'static str, v: &Option<Vector<N>>) -> crate::Result<()> {
    if let Some(v) = v {
        // `!(x > 0)` is deliberate: it is true for NaN.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !(x.is_finite() && **x > 0.0)) {
            return Err(crate::Error::InvalidParameter {
                field: crate::error::FieldPath::key(field).index(i),
                reason: format!(
                    "joint {} has limit {x}; every limit must be finite and > 0",
                    i + 1
                ),
            });
        }
    }
    Ok(())
}

impl<const N: usize> Limiter<N> {
    /// Validates `limits`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::Error::InvalidParameter) naming
    /// `max_velocity[i]` or `max_acceleration[i]` (`i` the 0-based joint) for a limit that is
    /// not finite and `> 0`; a controller validating its limits puts `limits.` in front.
    #[inline]
    pub fn new(limits: Limits<N>) -> crate::Result<Self> {
        check_positive_vector("max_velocity", &limits.max_velocity)?;
        check_positive_vector("max_acceleration", &limits.max_acceleration)?;
        Ok(Self { limits })
    }

    /// The limits.
    #[must_use]
    #[inline]
    pub fn limits(&self) -> &Limits<N> {
        &self.limits
    }

    /// Saturates the step from `prev` to `(q_new, v_new)` over `dt` \[s\]: the velocity change
    /// per joint at `max_acceleration · dt`, then the velocity at `max_velocity`; a saturated
    /// joint's position follows by the trapezoid rule from `prev`. Returns the limited
    /// position, velocity and the flags raised.
    #[must_use]
    #[inline]
    pub fn limit(
        &self,
        prev: &PhaseState<N>,
        q_new: &Vector<N>,
        v_new: &Vector<N>,
        dt: f64,
    ) -> (Vector<N>, Vector<N>, Status) {
        let mut flags = Status::OK;
        let (mut q, mut v) = (*q_new, *v_new);
        let mut touched = [false; N];
        if let Some(amax) = &self.limits.max_acceleration {
            for i in 0..N {
                let lim = amax[i] * dt;
                let dv = v[i] - prev.vel[i];
                if dv.abs() > lim {
                    v[i] = prev.vel[i] + lim.copysign(dv);
                    touched[i] = true;
                    flags |= Status::ACCELERATION_LIMITED;
                }
            }
        }
        if let Some(vmax) = &self.limits.max_velocity {
            for i in 0..N {
                if v[i].abs() > vmax[i] {
                    v[i] = vmax[i].copysign(v[i]);
                    touched[i] = true;
                    flags |= Status::VELOCITY_LIMITED;
                }
            }
        }
        for i in 0..N {
            if touched[i] {
                q[i] = prev.pos[i] + 0.5 * (prev.vel[i] + v[i]) * dt;
            }
        }
        (q, v, flags)
    }

    /// Saturates a commanded acceleration at `max_acceleration`, raising
    /// [`Status::ACCELERATION_LIMITED`] in `flags` when it does.
    #[inline]
    pub fn clamp_acceleration(&self, qdd: &mut Vector<N>, flags: &mut Status) {
        if let Some(amax) = &self.limits.max_acceleration {
            for i in 0..N {
                if qdd[i].abs() > amax[i] {
                    qdd[i] = amax[i].copysign(qdd[i]);
                    *flags |= Status::ACCELERATION_LIMITED;
                }
            }
        }
    }

    /// One cycle of braking a held command `cmd` over the brake's last accepted cycle time:
    /// per joint `v' = v − sign(v)·min(|v|, a_max·h)` and `q' = q + ½(v + v')·h`. `None`
    /// without [`Limits::max_acceleration`] or when `cmd` is at rest (the hold then stops at
    /// once); else `(q', v', h)`.
    #[must_use]
    #[inline]
    pub fn brake(&self, brake: &BrakeState, cmd: &PhaseState<N>) -> Option<(Vector<N>, Vector<N>, f64)> {
        let amax = self.limits.max_acceleration.as_ref()?;
        if cmd.vel.iter().all(|v| *v == 0.0) {
            return None;
        }
        let h = brake.last_dt;
        let v = cmd.vel;
        let mut v_new = v;
        for i in 0..N {
            let dv = amax[i] * h;
            v_new[i] = if v[i].abs() > dv {
                v[i] - dv.copysign(v[i])
            } else {
                0.0
            };
        }
        let q_new = cmd.pos + (v + v_new) * (0.5 * h);
        Some((q_new, v_new, h))
    }
}
