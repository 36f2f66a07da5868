//! External force inputs `F(t)` in task coordinates of the base frame \[N\].
//!
//! [`ForceProfile`] sums analytic pulses (the paper's canonical scenario is two sin² pulses);
//! [`SampledForce`] interpolates a recorded log linearly. Both are evaluated without allocating.

use crate::{Error, Result, Vector};

/// A force that can be sampled at any time `t` \[s\].
pub trait ForceInput<const M: usize> {
    /// The force at time `t` \[s\], M-vector \[N\].
    fn force(&self, t: f64) -> Vector<M>;

    /// The forces of `N` inputs at one time `t` \[s\]: element `i` is
    /// `inputs[i].force(t)` \[N\], bit for bit. An implementation may share work between
    /// the inputs (a [`ForceProfile`] evaluates the sine of sin² pulses that share their
    /// window once for all of them); the default evaluates each input on its own.
    fn force_each<const N: usize>(inputs: &[&Self; N], t: f64) -> [Vector<M>; N]
    where
        Self: Sized,
    {
        std::array::from_fn(|i| inputs[i].force(t))
    }
}

/// A constant force (for example a sensor reading held over one control cycle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantForce<const M: usize>(pub Vector<M>);

impl<const M: usize> ForceInput<M> for ConstantForce<M> {
    #[inline]
    fn force(&self, _t: f64) -> Vector<M> {
        self.0
    }
}

/// A force given by a closure `t ↦ F(t)`.
#[derive(Debug, Clone, Copy)]
pub struct FnForce<F>(pub F);

impl<const M: usize, F: Fn(f64) -> Vector<M>> ForceInput<M> for FnForce<F> {
    #[inline]
    fn force(&self, t: f64) -> Vector<M> {
        (self.0)(t)
    }
}

/// Shape of one force pulse over its window `[start, start + duration]`; zero outside it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)
)]
pub enum PulseShape {
    /// `A sin²(π (t − t₀)/T)`: smooth rise and fall (the canonical scenario's pulse).
    Sin2,
    /// `A` throughout the window.
    Constant,
    /// Rises linearly from 0 to `A` over the window, then drops to 0.
    Ramp,
    /// Rises linearly over `rise` \[s\], holds `A`, falls linearly over the last `rise` \[s\];
    /// `0 < rise ≤ duration / 2`.
    Trapezoid {
        /// Rise (and fall) time \[s\].
        rise: f64,
    },
}

/// One pulse `F(t) = a(t) u` with `u` a unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSegment<const M: usize> {
    shape: PulseShape,
    start: f64,
    duration: f64,
    amplitude: f64,
    direction: Vector<M>,
}

impl<const M: usize> ForceSegment<M> {
    /// A pulse of `shape` starting at `start` \[s\], lasting `duration` \[s\] (> 0), of peak
    /// magnitude `amplitude` \[N\] along `direction` (any non-zero vector; it is normalised).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `start`, `duration`, `amplitude`, `direction` or
    /// `rise`.
    pub fn new(
        shape: PulseShape,
        start: f64,
        duration: f64,
        amplitude: f64,
        direction: Vector<M>,
    ) -> Result<Self> {
        let bad = |field: &'static str, reason: &str| {
            Err(Error::InvalidParameter {
                field: field.into(),
                reason: reason.into(),
            })
        };
        if !start.is_finite() {
            return bad("start", "must be a finite time [s]");
        }
        if !(duration.is_finite() && duration > 0.0) {
            return bad("duration", "must be finite and > 0 [s]");
        }
        if !amplitude.is_finite() {
            return bad("amplitude", "must be finite [N]");
        }
        let n = direction.norm();
        if !(n.is_finite() && n > 0.0) {
            return bad("direction", "must be a finite, non-zero vector");
        }
        if let PulseShape::Trapezoid { rise } = shape {
            if !(rise.is_finite() && rise > 0.0 && rise <= duration / 2.0) {
                return bad("rise", "must satisfy 0 < rise <= duration / 2 [s]");
            }
        }
        Ok(Self {
            shape,
            start,
            duration,
            amplitude,
            direction: direction / n,
        })
    }

    /// Window start `t₀` \[s\].
    #[must_use]
    pub fn start(&self) -> f64 {
        self.start
    }
    /// Window length `T` \[s\].
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.duration
    }
    /// Window end `t₀ + T` \[s\].
    #[must_use]
    pub fn end(&self) -> f64 {
        self.start + self.duration
    }
    /// Peak magnitude \[N\].
    #[must_use]
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }
    /// Unit direction.
    #[must_use]
    pub fn direction(&self) -> &Vector<M> {
        &self.direction
    }
    /// Pulse shape.
    #[must_use]
    pub fn shape(&self) -> PulseShape {
        self.shape
    }

    /// The scalar magnitude `a(t)` \[N\].
    #[must_use]
    pub fn magnitude(&self, t: f64) -> f64 {
        let tau = t - self.start;
        if !(0.0..=self.duration).contains(&tau) {
            return 0.0;
        }
        let a = self.amplitude;
        match self.shape {
            PulseShape::Sin2 => {
                let s = (std::f64::consts::PI * tau / self.duration).sin();
                a * s * s
            }
            PulseShape::Constant => a,
            PulseShape::Ramp => {
                if tau >= self.duration {
                    0.0
                } else {
                    a * tau / self.duration
                }
            }
            PulseShape::Trapezoid { rise } => {
                let ramp = (tau / rise).min((self.duration - tau) / rise).min(1.0);
                a * ramp
            }
        }
    }
}

/// A sum of force pulses.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ForceProfile<const M: usize> {
    segments: Vec<ForceSegment<M>>,
}

impl<const M: usize> ForceProfile<M> {
    /// A profile of the given pulses (may overlap; they add).
    #[must_use]
    pub fn new(segments: Vec<ForceSegment<M>>) -> Self {
        Self { segments }
    }
    /// The pulses.
    #[must_use]
    pub fn segments(&self) -> &[ForceSegment<M>] {
        &self.segments
    }
}

impl ForceProfile<2> {
    /// The canonical scenario of spec §5: `20 N` sin² pulses of `5 s`, first along `−y` at
    /// `t = 0`, then along `−x` at `t = 10 s`.
    #[must_use]
    pub fn canonical() -> Self {
        let seg = |t0, u: [f64; 2]| ForceSegment {
            shape: PulseShape::Sin2,
            start: t0,
            duration: 5.0,
            amplitude: 20.0,
            direction: Vector::<2>::new(u[0], u[1]),
        };
        Self::new(vec![seg(0.0, [0.0, -1.0]), seg(10.0, [-1.0, 0.0])])
    }
}

impl<const M: usize> ForceInput<M> for ForceProfile<M> {
    #[inline]
    fn force(&self, t: f64) -> Vector<M> {
        let mut f = Vector::<M>::zeros();
        for s in &self.segments {
            let a = s.magnitude(t);
            if a != 0.0 {
                f += s.direction * a;
            }
        }
        f
    }

    /// [`ForceInput::force`] of every profile, with the sine `sin(π (t − t₀)/T)` of a sin²
    /// pulse shared between profiles whose pulse of the same index (one of the first
    /// [`SHARED_WINDOWS`]) has the same window `(t₀, T)` as the last profile's that computed
    /// it — as a sweep's cells have. The operations on each profile are those of
    /// [`ForceSegment::magnitude`], so the result is bit for bit that of `force`. Allocates
    /// nothing.
    fn force_each<const N: usize>(inputs: &[&Self; N], t: f64) -> [Vector<M>; N] {
        if let Some(first) = inputs.first() {
            if inputs.iter().all(|p| same_windows(p, first)) {
                return force_each_aligned(inputs, &first.segments, t);
            }
        }
        // By pulse index: the window's start and duration (as bits; a NaN start, which no
        // pulse has, marks an empty slot) and its sine at `t`.
        let mut memo = [(u64::MAX, 0u64, 0.0f64); SHARED_WINDOWS];
        std::array::from_fn(|i| {
            let mut f = Vector::<M>::zeros();
            for (k, s) in inputs[i].segments.iter().enumerate() {
                let a = if s.shape == PulseShape::Sin2 {
                    let tau = t - s.start;
                    if (0.0..=s.duration).contains(&tau) {
                        let key = (s.start.to_bits(), s.duration.to_bits());
                        let sn = match memo.get_mut(k) {
                            Some(slot) if (slot.0, slot.1) == key => slot.2,
                            slot => {
                                let sn = (std::f64::consts::PI * tau / s.duration).sin();
                                if let Some(slot) = slot {
                                    *slot = (key.0, key.1, sn);
                                }
                                sn
                            }
                        };
                        s.amplitude * sn * sn
                    } else {
                        0.0
                    }
                } else {
                    s.magnitude(t)
                };
                if a != 0.0 {
                    f += s.direction * a;
                }
            }
            f
        })
    }
}

/// Whether `p` has the pulses of `q` up to amplitude and direction: as many, each with the
/// same shape and the same window, bit for bit.
fn same_windows<const M: usize>(p: &ForceProfile<M>, q: &ForceProfile<M>) -> bool {
    p.segments.len() == q.segments.len()
        && p.segments.iter().zip(&q.segments).all(|(a, b)| {
            a.shape == b.shape
                && a.start.to_bits() == b.start.to_bits()
                && a.duration.to_bits() == b.duration.to_bits()
        })
}

/// [`ForceInput::force`] of profiles whose pulses share shapes and windows (`window`, the
/// first profile's; [`same_windows`]), as a sweep's cells do: the window test and the sin²
/// sine once per pulse for all profiles, then each profile's own magnitude and sum, with
/// the operations of [`ForceSegment::magnitude`] and `force` in their order.
fn force_each_aligned<const M: usize, const N: usize>(
    inputs: &[&ForceProfile<M>; N],
    window: &[ForceSegment<M>],
    t: f64,
) -> [Vector<M>; N] {
    let mut out = [Vector::<M>::zeros(); N];
    for (k, w) in window.iter().enumerate() {
        let tau = t - w.start;
        if !(0.0..=w.duration).contains(&tau) {
            // Every profile's magnitude is zero: nothing is added.
            continue;
        }
        if w.shape == PulseShape::Sin2 {
            let sn = (std::f64::consts::PI * tau / w.duration).sin();
            for (f, p) in out.iter_mut().zip(inputs) {
                let s = &p.segments[k];
                let a = s.amplitude * sn * sn;
                if a != 0.0 {
                    *f += s.direction * a;
                }
            }
        } else {
            for (f, p) in out.iter_mut().zip(inputs) {
                let s = &p.segments[k];
                let a = s.magnitude(t);
                if a != 0.0 {
                    *f += s.direction * a;
                }
            }
        }
    }
    out
}

/// Pulses per profile (the first ones) whose sin² sine [`ForceProfile::force_each`] shares
/// between profiles.
pub const SHARED_WINDOWS: usize = 4;

/// A recorded force log, linearly interpolated between samples and zero outside
/// `[t_first, t_last]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledForce<const M: usize> {
    t: Vec<f64>,
    f: Vec<Vector<M>>,
}

impl<const M: usize> SampledForce<M> {
    /// A log from strictly increasing finite times `t` \[s\] and finite forces `f` \[N\].
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the sample (`samples`) whose index is given in the
    /// reason, when times do not increase or a value is not finite.
    pub fn new(t: Vec<f64>, f: Vec<Vector<M>>) -> Result<Self> {
        Self::checked(t, f, false)
    }

    /// [`SampledForce::new`] with non-finite forces kept as they are: a sensor's dropped
    /// readings (`NaN`), for a consumer that handles them, such as the admittance controller,
    /// which holds its command on a non-finite wrench. Between such a sample and its
    /// neighbours the interpolated force is non-finite too.
    ///
    /// # Errors
    /// As [`SampledForce::new`], for the times and the lengths only.
    pub fn with_gaps(t: Vec<f64>, f: Vec<Vector<M>>) -> Result<Self> {
        Self::checked(t, f, true)
    }

    fn checked(t: Vec<f64>, f: Vec<Vector<M>>, gaps: bool) -> Result<Self> {
        if t.len() != f.len() || t.is_empty() {
            return Err(Error::InvalidParameter {
                field: "samples".into(),
                reason: format!(
                    "need as many times as forces, at least one ({} vs {})",
                    t.len(),
                    f.len()
                ),
            });
        }
        for i in 0..t.len() {
            if !t[i].is_finite() || (!gaps && f[i].iter().any(|v| !v.is_finite())) {
                return Err(Error::InvalidParameter {
                    field: "samples".into(),
                    reason: format!("sample {i} is not finite"),
                });
            }
            if i > 0 && t[i] <= t[i - 1] {
                return Err(Error::InvalidParameter {
                    field: "samples".into(),
                    reason: format!(
                        "sample {i}: time {} does not increase (previous {})",
                        t[i],
                        t[i - 1]
                    ),
                });
            }
        }
        Ok(Self { t, f })
    }
    /// Sample times \[s\].
    #[must_use]
    pub fn times(&self) -> &[f64] {
        &self.t
    }
    /// Sampled forces \[N\].
    #[must_use]
    pub fn forces(&self) -> &[Vector<M>] {
        &self.f
    }
}

impl<const M: usize> ForceInput<M> for SampledForce<M> {
    fn force(&self, t: f64) -> Vector<M> {
        let n = self.t.len();
        if !(t >= self.t[0] && t <= self.t[n - 1]) {
            return Vector::zeros();
        }
        // First index with time > t.
        let i = self.t.partition_point(|&ti| ti <= t);
        if i >= n {
            return self.f[n - 1];
        }
        let (t0, t1) = (self.t[i - 1], self.t[i]);
        let w = (t - t0) / (t1 - t0);
        self.f[i - 1] * (1.0 - w) + self.f[i] * w
    }
}
