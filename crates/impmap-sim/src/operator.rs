//! The simulated operator and force sensor of the planar hardware experiment (spec §5).
//!
//! # The hand
//!
//! A person pushing a robot's end-effector does not apply a prescribed force: the hand is a
//! spring–damper whose own target moves, so the force depends on how the robot gives way.
//! [`Hand`] models that along a push direction `u` (a unit vector of the base frame) and the
//! lateral direction `n = (−u_y, u_x)`:
//!
//! - the hand's target travels along `u` by `s(t)` from the contact point `X₀` — a
//!   minimum-jerk reach `0 → reach` over `reach_time` from `start`, a hold of `hold_time`,
//!   then a minimum-jerk release `reach → −retract` over `release_time` (the hand withdraws
//!   behind the contact point), and nothing after;
//! - with the robot's deviation `p = u·(X − X₀)` and rate `ṗ` along the push, the push force is
//!   `f = k (s − p) + d (ṡ − ṗ)` while the hand touches the end-effector (`s > p`) and presses
//!   (`f > 0`); otherwise contact is lost and the whole force is zero — a hand can push, not
//!   pull;
//! - while in contact the hand also holds the end-effector weakly on its line,
//!   `f_n = −k_n q − d_n q̇` with `q = n·(X − X₀)`: the small lateral force a person exerts
//!   without meaning to, which the paper's axis selection removes.
//!
//! The force on the end-effector is `F = f u + f_n n` \[N\], base frame.
//!
//! # The sensor
//!
//! [`ForceSensor`] reads `F + b + w`: a constant bias `b` \[N\] and white Gaussian noise `w` of
//! per-axis standard deviation `σ` \[N\], drawn from a ChaCha8 generator seeded explicitly, so a
//! run is reproducible bit for bit on every platform.

// `!(x > 0)` is deliberate: it is true for NaN, which must count as no contact.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use impmap::{Error, Result, Vector};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Minimum-jerk blend `σ(τ) = 10τ³ − 15τ⁴ + 6τ⁵` of `τ ∈ [0, 1]` and its derivative `dσ/dτ`.
#[must_use]
pub fn minimum_jerk(tau: f64) -> (f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let s = t2 * t * (10.0 + t * (-15.0 + 6.0 * t));
    let ds = 30.0 * t2 * (1.0 - t) * (1.0 - t);
    (s, ds)
}

/// Parameters of the operator's hand (see the [module docs](self)). Plain data; checked by
/// [`HandParams::validate`] (a [`crate::planar::PlanarLoop`] checks them when it is built).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandParams {
    /// Push direction `u`, unit vector, base frame.
    pub direction: Vector<2>,
    /// Hand stiffness along the push `k` \[N/m\], `> 0`.
    pub stiffness: f64,
    /// Hand damping along the push `d` \[N·s/m\], `≥ 0`.
    pub damping: f64,
    /// Lateral stiffness `k_n` \[N/m\], `≥ 0`.
    pub lateral_stiffness: f64,
    /// Lateral damping `d_n` \[N·s/m\], `≥ 0`.
    pub lateral_damping: f64,
    /// Time the reach starts \[s\], `≥ 0`.
    pub start: f64,
    /// Duration of the reach \[s\], `> 0`.
    pub reach_time: f64,
    /// Distance the hand's target travels along `u` \[m\], `> 0`.
    pub reach: f64,
    /// Duration of the hold \[s\], `≥ 0`.
    pub hold_time: f64,
    /// Duration of the release \[s\], `> 0`.
    pub release_time: f64,
    /// How far behind the contact point the target ends after the release \[m\], `≥ 0`.
    pub retract: f64,
}

impl HandParams {
    /// Checks every field's range (as documented on the field; `direction` a unit vector to
    /// `1e-9`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first offending field as `hand.<field>`.
    pub fn validate(&self) -> Result<()> {
        let d = self.direction;
        if !(d.iter().all(|v| v.is_finite()) && (d.norm() - 1.0).abs() <= 1e-9) {
            return Err(invalid(
                "hand.direction",
                format!("must be a unit vector, got [{}, {}]", d[0], d[1]),
            ));
        }
        let checks: [(&'static str, f64, bool); 10] = [
            ("hand.stiffness", self.stiffness, true),
            ("hand.damping", self.damping, false),
            ("hand.lateral_stiffness", self.lateral_stiffness, false),
            ("hand.lateral_damping", self.lateral_damping, false),
            ("hand.start", self.start, false),
            ("hand.reach_time", self.reach_time, true),
            ("hand.reach", self.reach, true),
            ("hand.hold_time", self.hold_time, false),
            ("hand.release_time", self.release_time, true),
            ("hand.retract", self.retract, false),
        ];
        for (field, v, strict) in checks {
            check_range(field, v, strict)?;
        }
        Ok(())
    }
}

/// `v` finite and `> 0` (`strict`) or `≥ 0`.
fn check_range(field: &'static str, v: f64, strict: bool) -> Result<()> {
    let ok = v.is_finite() && if strict { v > 0.0 } else { v >= 0.0 };
    if ok {
        Ok(())
    } else {
        let want = if strict { "> 0" } else { "≥ 0" };
        Err(invalid(field, format!("must be finite and {want}, got {v}")))
    }
}

fn invalid(field: &'static str, reason: String) -> Error {
    Error::InvalidParameter {
        field: field.into(),
        reason,
    }
}

/// The operator's hand: target motion and contact force (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hand {
    p: HandParams,
    normal: Vector<2>,
}

impl Hand {
    /// A hand with parameters `p` (`p.direction` must be a unit vector).
    #[must_use]
    pub fn new(p: HandParams) -> Self {
        let u = p.direction;
        Self {
            p,
            normal: Vector::<2>::new(-u[1], u[0]),
        }
    }

    /// The hand's parameters.
    #[must_use]
    pub fn params(&self) -> &HandParams {
        &self.p
    }

    /// The target's travel along `u`, `s(t)` \[m\], and its rate `ṡ(t)` \[m/s\].
    #[must_use]
    pub fn target(&self, t: f64) -> (f64, f64) {
        let p = &self.p;
        let release = p.start + p.reach_time + p.hold_time;
        if t <= p.start {
            (0.0, 0.0)
        } else if t < p.start + p.reach_time {
            let (s, ds) = minimum_jerk((t - p.start) / p.reach_time);
            (p.reach * s, p.reach * ds / p.reach_time)
        } else if t <= release {
            (p.reach, 0.0)
        } else {
            let span = -p.retract - p.reach;
            let (s, ds) = minimum_jerk((t - release) / p.release_time);
            (p.reach + span * s, span * ds / p.release_time)
        }
    }

    /// Force of the hand on the end-effector \[N\], base frame, at time `t` \[s\] for the
    /// end-effector's deviation `xe = X − X₀` \[m\] and velocity `xd` \[m/s\]. Zero without contact.
    #[inline]
    #[must_use]
    pub fn force(&self, t: f64, xe: &Vector<2>, xd: &Vector<2>) -> Vector<2> {
        let p = &self.p;
        let (s, ds) = self.target(t);
        let u = &p.direction;
        let depth = s - u.dot(xe);
        if !(depth > 0.0) {
            return Vector::zeros();
        }
        let push = p.stiffness * depth + p.damping * (ds - u.dot(xd));
        if !(push > 0.0) {
            return Vector::zeros();
        }
        let n = &self.normal;
        let lateral = -p.lateral_stiffness * n.dot(xe) - p.lateral_damping * n.dot(xd);
        u * push + n * lateral
    }
}

/// Parameters of the simulated force sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorParams {
    /// Constant bias `b` added to every reading \[N\], sensor (= base) frame.
    pub bias: Vector<2>,
    /// Per-axis standard deviation `σ` of the white Gaussian noise \[N\], each `≥ 0`.
    pub noise_std: Vector<2>,
    /// Seed of the noise generator (ChaCha8).
    pub seed: u64,
}

impl SensorParams {
    /// Checks the bias (finite) and the noise (finite, `≥ 0`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `sensor.bias` or `sensor.noise_std`.
    pub fn validate(&self) -> Result<()> {
        if !self.bias.iter().all(|v| v.is_finite()) {
            return Err(invalid("sensor.bias", "must be finite".into()));
        }
        for &sd in self.noise_std.iter() {
            check_range("sensor.noise_std", sd, false)?;
        }
        Ok(())
    }
}

/// A force sensor reading `F + b + w` with seeded Gaussian noise (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct ForceSensor {
    params: SensorParams,
    rng: ChaCha8Rng,
}

impl ForceSensor {
    /// A sensor whose noise sequence starts from `params.seed`.
    #[must_use]
    pub fn new(params: SensorParams) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(params.seed),
            params,
        }
    }

    /// The sensor's parameters.
    #[must_use]
    pub fn params(&self) -> &SensorParams {
        &self.params
    }

    /// One reading of the true force `f` \[N\]: `f + b + w`. Allocation-free.
    #[inline]
    pub fn read(&mut self, f: &Vector<2>) -> Vector<2> {
        let mut out = f + self.params.bias;
        for i in 0..2 {
            let sd = self.params.noise_std[i];
            if sd > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                out[i] += sd * z;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hand() -> Hand {
        Hand::new(HandParams {
            direction: Vector::<2>::new(0.0, -1.0),
            stiffness: 400.0,
            damping: 20.0,
            lateral_stiffness: 30.0,
            lateral_damping: 3.0,
            start: 1.0,
            reach_time: 3.0,
            reach: 0.3,
            hold_time: 5.0,
            release_time: 1.5,
            retract: 0.05,
        })
    }

    #[test]
    fn minimum_jerk_has_zero_rate_at_both_ends_and_its_derivative_is_exact() {
        assert_eq!(minimum_jerk(0.0), (0.0, 0.0));
        let (s1, d1) = minimum_jerk(1.0);
        assert!((s1 - 1.0).abs() < 1e-15 && d1.abs() < 1e-15);
        assert!((minimum_jerk(0.5).0 - 0.5).abs() < 1e-15);
        for tau in [0.1, 0.37, 0.5, 0.81] {
            let h = 1e-6;
            let fd = (minimum_jerk(tau + h).0 - minimum_jerk(tau - h).0) / (2.0 * h);
            assert!((fd - minimum_jerk(tau).1).abs() < 1e-8, "τ = {tau}");
        }
    }

    #[test]
    fn target_reaches_holds_and_withdraws_continuously() {
        let h = hand();
        assert_eq!(h.target(0.5), (0.0, 0.0));
        assert!((h.target(4.0).0 - 0.3).abs() < 1e-15);
        assert_eq!(h.target(6.0), (0.3, 0.0));
        assert!((h.target(20.0).0 + 0.05).abs() < 1e-15);
        // Continuity of s(t) and ṡ(t) across the phase boundaries, and ṡ = ds/dt inside.
        for t in [1.0, 4.0, 9.0, 10.5] {
            let (a, da) = h.target(t - 1e-9);
            let (b, db) = h.target(t + 1e-9);
            assert!((a - b).abs() < 1e-8 && (da - db).abs() < 1e-6, "t = {t}");
        }
        for t in [2.2, 9.7] {
            let e = 1e-6;
            let fd = (h.target(t + e).0 - h.target(t - e).0) / (2.0 * e);
            assert!((fd - h.target(t).1).abs() < 1e-7, "t = {t}");
        }
    }

    #[test]
    fn force_is_a_unilateral_spring_damper_along_the_push() {
        let h = hand();
        let zero = Vector::<2>::zeros();
        // Hold phase, robot 0.1 m along −y and 0.02 m off the line, at rest.
        let xe = Vector::<2>::new(0.02, -0.1);
        let f = h.force(6.0, &xe, &zero);
        // Push: 400 · (0.3 − 0.1) = 80 N along −y. Lateral: n = (1, 0), −30 · 0.02 = −0.6 N.
        assert!((f - Vector::<2>::new(-0.6, -80.0)).norm() < 1e-12, "{f}");
        // Moving away from the hand along the push lowers the force by d·ṗ.
        let f = h.force(6.0, &xe, &Vector::<2>::new(0.0, -0.5));
        assert!((f[1] + 80.0 - 10.0).abs() < 1e-12, "{f}");
        // The robot ahead of the target: no contact, no force (no pulling).
        assert_eq!(h.force(6.0, &Vector::<2>::new(0.02, -0.35), &zero), zero);
        // Fast retreat of the end-effector: the damper would pull, so contact is lost.
        assert_eq!(h.force(6.0, &xe, &Vector::<2>::new(0.0, -5.0)), zero);
        // Before the reach the hand only touches.
        assert_eq!(h.force(0.5, &zero, &zero), zero);
    }

    #[test]
    fn validation_names_the_offending_field() {
        let good = *hand().params();
        assert_eq!(good.validate(), Ok(()));
        let field = |p: HandParams| match p.validate() {
            Err(Error::InvalidParameter { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let bent = HandParams {
            direction: Vector::<2>::new(0.0, -1.1),
            ..good
        };
        assert_eq!(field(bent), "hand.direction");
        assert_eq!(
            field(HandParams {
                stiffness: 0.0,
                ..good
            }),
            "hand.stiffness"
        );
        assert_eq!(
            field(HandParams {
                hold_time: -1.0,
                ..good
            }),
            "hand.hold_time"
        );
        assert_eq!(
            field(HandParams {
                retract: f64::NAN,
                ..good
            }),
            "hand.retract"
        );
        // Zero where zero is allowed.
        assert_eq!(HandParams { damping: 0.0, ..good }.validate(), Ok(()));
        let s = SensorParams {
            bias: Vector::zeros(),
            noise_std: Vector::<2>::new(0.1, -0.1),
            seed: 1,
        };
        assert!(matches!(
            s.validate(),
            Err(Error::InvalidParameter { field, .. }) if field == "sensor.noise_std"
        ));
    }

    #[test]
    fn sensor_noise_is_seeded_and_has_the_configured_spread() {
        let p = SensorParams {
            bias: Vector::<2>::new(0.3, -0.5),
            noise_std: Vector::<2>::new(0.2, 0.05),
            seed: 7,
        };
        let mut a = ForceSensor::new(p);
        let mut b = ForceSensor::new(p);
        let f = Vector::<2>::new(1.0, -2.0);
        let n = 20_000;
        let mut sum = Vector::<2>::zeros();
        let mut sq = Vector::<2>::zeros();
        for _ in 0..n {
            let ra = a.read(&f);
            assert_eq!(ra, b.read(&f), "same seed, same sequence");
            let w = ra - f - p.bias;
            sum += w;
            sq += w.component_mul(&w);
        }
        let mean = sum / n as f64;
        let sd = (sq / n as f64 - mean.component_mul(&mean)).map(f64::sqrt);
        // Standard error of the mean σ/√n ≈ 1.4e-3 and 3.5e-4; of σ about σ/√(2n).
        assert!(mean[0].abs() < 6e-3 && mean[1].abs() < 1.5e-3, "{mean}");
        assert!(
            (sd[0] / 0.2 - 1.0).abs() < 0.03 && (sd[1] / 0.05 - 1.0).abs() < 0.03,
            "{sd}"
        );
        let mut c = ForceSensor::new(SensorParams { seed: 8, ..p });
        let mut a = ForceSensor::new(p);
        assert_ne!(a.read(&f), c.read(&f), "another seed, another sequence");
        let mut quiet = ForceSensor::new(SensorParams {
            noise_std: Vector::zeros(),
            ..p
        });
        assert_eq!(quiet.read(&f), f + p.bias);
    }
}
