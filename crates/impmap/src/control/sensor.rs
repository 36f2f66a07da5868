//! Force sensor processing: bias (tare) removal, rotation to the base frame, first-order
//! low-pass filter, dead-band and axis selection.
//!
//! Every stage is off unless configured. The order of operations, applied once per cycle by
//! [`ForcePipeline::process`] to the raw reading `w` (sensor frame):
//!
//! 1. **validate** — a non-finite component rejects the reading ([`Rejection::NonFinite`]);
//! 2. **bias** — `f = w − b` in the sensor frame (`b` is the fixed [`SensorConfig::bias`],
//!    replaced by [`ForcePipeline::tare`]);
//! 3. **tool gravity** (6-D, with [`SensorConfig::tool`]) — `f ← f − w_g(R_s)`, the wrench the
//!    tool's weight exerts on the sensor at the current sensor orientation
//!    `R_s = base_R_tip · tip_R_sensor` ([`Tool::gravity_wrench`]); recomputed every cycle,
//!    since the weight turns with the tip and cannot be tared once;
//! 4. **range** — `‖f‖ > max_force` rejects the reading ([`Rejection::OverLimit`]); a rejected
//!    reading never enters the filter;
//! 5. **rotate** — to the base frame: with [`SensorConfig::mount`] (6-D) the wrench is moved to
//!    the tip origin in base axes ([`SensorMount::to_tip_in_base`], the moment carried across
//!    the offset) at the current tip orientation; otherwise `f ← R f` with the fixed
//!    `R` = [`SensorConfig::rotation`], base frame from sensor frame;
//! 6. **low-pass** — `y ← y + α (f − y)`, `α = 1 − exp(−dt/τ_f)`, `τ_f = 1/(2π f_c)`: the exact
//!    discretisation of `τ_f ẏ + y = f` for a reading held over the actual cycle time `dt`, so
//!    the step response is `1 − exp(−t/τ_f)` at every sample whatever the cycle time;
//! 7. **dead-band** — per base axis, `fᵢ ← sign(fᵢ) max(|fᵢ| − dbᵢ, 0)` (continuous);
//! 8. **axis selection** — per base axis, multiply by 1 (kept) or 0 (dropped), as the paper
//!    does to keep a push on one axis.
//!
//! The filter runs in the base frame, before the (nonlinear) dead-band, so noise is smoothed
//! before it is cut. The tip orientation of stages 3 and 5 is passed in each cycle
//! ([`ForcePipeline::process_at`]); the controller passes its command's. Nothing here
//! allocates.

use super::wrench::{SensorMount, Tool, Wrench};
use crate::error::FieldPath;
use crate::robot::GRAVITY;
use crate::{Error, Matrix, Result, Vector};

/// Tolerance of the orthonormality check of [`SensorConfig::rotation`]:
/// `max |RᵀR − I| ≤ ROTATION_TOL`.
pub const ROTATION_TOL: f64 = 1e-9;

/// Configuration of the force processing; every stage is off when its field is `None`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorConfig<const M: usize> {
    /// Fixed bias subtracted from every raw reading, sensor frame, M-vector \[N\].
    pub bias: Option<Vector<M>>,
    /// Rotation `R` taking sensor-frame components to base-frame components (`f_base = R
    /// f_sensor`), `M×M`, orthonormal with `det R = +1`.
    pub rotation: Option<Matrix<M, M>>,
    /// Cut-off frequency `f_c` of the first-order low-pass filter \[Hz\], `> 0`.
    pub cutoff_hz: Option<f64>,
    /// Per base axis dead-band width \[N\], each `≥ 0`.
    pub dead_band: Option<Vector<M>>,
    /// Per base axis: `true` keeps the component, `false` multiplies it by zero. At least one
    /// axis must be kept.
    pub keep_axes: Option<[bool; M]>,
    /// Largest accepted magnitude `‖w − b‖` of a bias-removed reading \[N\], `> 0`; larger
    /// readings are rejected as out of range.
    pub max_force: Option<f64>,
    /// Where a six-axis sensor sits on the tip (`M = 6` only; excludes `rotation`): the
    /// reading is taken to the tip origin in base axes at the current tip orientation.
    pub mount: Option<SensorMount>,
    /// The tool the sensor carries (`M = 6` only): its weight is removed every cycle at the
    /// current sensor orientation.
    pub tool: Option<Tool>,
    /// Gravity in base axes [m/s²] for the tool's weight; `None` is [`GRAVITY`]
    /// (`(0, 0, −9.81)`).
    pub gravity: Option<Vector<3>>,
}

impl<const M: usize> SensorConfig<M> {
    /// No processing at all: the raw reading is used as it is (base frame = sensor frame).
    #[must_use]
    pub fn raw() -> Self {
        Self::default()
    }

    /// Keeps only base axis `axis` (0-based), as the paper does for a push along one axis.
    /// An `axis ≥ M` keeps nothing and is rejected by validation.
    #[must_use]
    pub fn with_only_axis(mut self, axis: usize) -> Self {
        let mut keep = [false; M];
        if let Some(k) = keep.get_mut(axis) {
            *k = true;
        }
        self.keep_axes = Some(keep);
        self
    }

    /// Checks every configured stage.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field by its path within the sensor
    /// configuration: `bias[i]`, `rotation`, `cutoff_hz`, `dead_band[i]`, `keep_axes`,
    /// `max_force`, `mount`, `mount.rotation`, `mount.offset`, `tool`, `tool.mass`,
    /// `tool.com` or `gravity[i]` (`i` the 0-based component). A controller validating its
    /// sensor puts `sensor.` in front.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: FieldPath, reason: String| Err(Error::InvalidParameter { field, reason });
        let key = FieldPath::key;
        if M != 6 {
            if self.mount.is_some() {
                return bad(
                    key("mount"),
                    format!("a sensor mount needs a six-axis wrench (got {M} components)"),
                );
            }
            if self.tool.is_some() {
                return bad(
                    key("tool"),
                    format!("tool gravity compensation needs a six-axis wrench (got {M} components)"),
                );
            }
        }
        if let Some(m) = &self.mount {
            m.validate().map_err(|e| e.within("mount"))?;
            if self.rotation.is_some() {
                return bad(
                    key("rotation"),
                    "give either a fixed rotation or a mount, not both: the mount turns the reading with the tip".into(),
                );
            }
        }
        if let Some(t) = &self.tool {
            t.validate().map_err(|e| e.within("tool"))?;
        }
        if let Some(g) = &self.gravity {
            if let Some(i) = g.iter().position(|v| !v.is_finite()) {
                return bad(
                    key("gravity").index(i),
                    "every component must be finite [m/s²]".into(),
                );
            }
        }
        if let Some(b) = &self.bias {
            if let Some(i) = b.iter().position(|v| !v.is_finite()) {
                return bad(key("bias").index(i), "every component must be finite [N]".into());
            }
        }
        if let Some(r) = &self.rotation {
            if r.iter().any(|v| !v.is_finite()) {
                return bad(key("rotation"), "every element must be finite".into());
            }
            let err = (r.tr_mul(r) - Matrix::<M, M>::identity()).amax();
            if err > ROTATION_TOL {
                return bad(
                    key("rotation"),
                    format!("is not orthonormal (max |RᵀR − I| = {err:.3e}, tolerance {ROTATION_TOL:.0e})"),
                );
            }
            // Construction time only: a dynamic copy reaches nalgebra's LU determinant.
            let det = nalgebra::DMatrix::from_column_slice(M, M, r.as_slice()).determinant();
            if det <= 0.0 {
                return bad(
                    key("rotation"),
                    format!("is a reflection (det = {det:.6}); a rotation has det = +1"),
                );
            }
        }
        if let Some(fc) = self.cutoff_hz {
            if !(fc.is_finite() && fc > 0.0) {
                return bad(
                    key("cutoff_hz"),
                    format!("{fc} is not a finite frequency > 0 [Hz]"),
                );
            }
        }
        if let Some(db) = &self.dead_band {
            if let Some(i) = db.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                return bad(
                    key("dead_band").index(i),
                    "every width must be finite and >= 0 [N]".into(),
                );
            }
        }
        if let Some(keep) = &self.keep_axes {
            if !keep.iter().any(|&k| k) {
                return bad(
                    key("keep_axes"),
                    "keeps no axis; the force would always be zero".into(),
                );
            }
        }
        if let Some(max) = self.max_force {
            if !(max.is_finite() && max > 0.0) {
                return bad(key("max_force"), format!("{max} is not a finite force > 0 [N]"));
            }
        }
        Ok(())
    }
}

/// Why [`ForcePipeline::process`] rejected a reading. Plain data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rejection {
    /// A component of the raw reading is NaN or infinite.
    NonFinite,
    /// The bias- and weight-removed magnitude exceeds [`SensorConfig::max_force`].
    OverLimit {
        /// `‖w − b‖` \[N\].
        magnitude: f64,
    },
    /// The cycle time is not finite and `> 0`.
    InvalidDt,
}

/// The force processing of [`SensorConfig`] with its state (bias, filter, last reading).
#[derive(Debug, Clone, PartialEq)]
pub struct ForcePipeline<const M: usize> {
    config: SensorConfig<M>,
    bias: Vector<M>,
    rotation: Matrix<M, M>,
    keep: Vector<M>,
    filter_tau: Option<f64>,
    filtered: Vector<M>,
    alpha_cache: (f64, f64),
    last_raw: Option<Vector<M>>,
    gravity: Vector<3>,
    /// The tool's gravity wrench removed from the last reading, sensor frame.
    last_weight: Vector<M>,
}

impl<const M: usize> ForcePipeline<M> {
    /// A pipeline for a validated `config`, with the filter state at zero (no force).
    ///
    /// # Errors
    /// As [`SensorConfig::validate`].
    pub fn new(config: SensorConfig<M>) -> Result<Self> {
        config.validate()?;
        let keep = match &config.keep_axes {
            Some(k) => Vector::<M>::from_fn(|i, _| if k[i] { 1.0 } else { 0.0 }),
            None => Vector::<M>::repeat(1.0),
        };
        Ok(Self {
            bias: config.bias.unwrap_or_else(Vector::zeros),
            rotation: config.rotation.unwrap_or_else(Matrix::identity),
            keep,
            filter_tau: config.cutoff_hz.map(|fc| 1.0 / (std::f64::consts::TAU * fc)),
            filtered: Vector::zeros(),
            alpha_cache: (f64::NAN, 0.0),
            last_raw: None,
            gravity: config.gravity.unwrap_or(GRAVITY),
            last_weight: Vector::zeros(),
            config,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &SensorConfig<M> {
        &self.config
    }

    /// The bias currently subtracted, sensor frame \[N\].
    #[must_use]
    pub fn bias(&self) -> &Vector<M> {
        &self.bias
    }

    /// Time constant `τ_f = 1/(2π f_c)` of the low-pass filter \[s\], if it is on.
    #[must_use]
    pub fn filter_time_constant(&self) -> Option<f64> {
        self.filter_tau
    }

    /// The last finite raw reading seen, sensor frame \[N\].
    #[must_use]
    pub fn last_raw(&self) -> Option<&Vector<M>> {
        self.last_raw.as_ref()
    }

    /// Tare: from now on subtract the last finite raw reading, so that reading maps to zero.
    /// With a [`SensorConfig::tool`] the tool's weight at that reading's orientation is kept
    /// out of the bias (it is removed each cycle on its own), so the bias is the sensor's
    /// offset only. Returns the new bias (sensor frame \[N\]), or `None` (bias unchanged) when
    /// no finite reading has been seen yet. The filter state is kept, so the processed force
    /// moves to its new value through the filter rather than jumping.
    pub fn tare(&mut self) -> Option<Vector<M>> {
        let raw = self.last_raw?;
        self.bias = raw - self.last_weight;
        Some(self.bias)
    }

    /// Resets the filter state to zero force and forgets the last reading; the bias is kept.
    pub fn reset(&mut self) {
        self.filtered = Vector::zeros();
        self.last_raw = None;
        self.last_weight = Vector::zeros();
    }

    /// Processes one raw reading `raw` (sensor frame \[N\]) held over a cycle of `dt` \[s\] and
    /// returns the force in the base frame \[N\] (order of operations: see the module docs),
    /// for a pipeline without mount or tool (the tip orientation is taken as the identity).
    ///
    /// # Errors
    /// A [`Rejection`]; the filter state is then unchanged.
    pub fn process(&mut self, raw: &Vector<M>, dt: f64) -> std::result::Result<Vector<M>, Rejection> {
        self.process_at(raw, dt, None)
    }

    /// As [`ForcePipeline::process`], with the tip orientation `base_r_tip` (3×3, tip axes as
    /// columns in base axes) of this cycle for the mount and the tool's weight; `None` is the
    /// identity. Returns the wrench at the tip origin in base axes [N, N·m] when a mount is
    /// configured, else the rotated reading.
    ///
    /// # Errors
    /// A [`Rejection`]; the filter state is then unchanged.
    pub fn process_at(
        &mut self,
        raw: &Vector<M>,
        dt: f64,
        base_r_tip: Option<&Matrix<3, 3>>,
    ) -> std::result::Result<Vector<M>, Rejection> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Rejection::InvalidDt);
        }
        if raw.iter().any(|v| !v.is_finite()) {
            return Err(Rejection::NonFinite);
        }
        let r_tip = base_r_tip.copied().unwrap_or_else(Matrix::identity);
        if r_tip.iter().any(|v| !v.is_finite()) {
            return Err(Rejection::NonFinite);
        }
        self.last_raw = Some(*raw);
        let mut unbiased = raw - self.bias;
        // M = 6 whenever a mount or a tool is configured (validated).
        let mount = self.config.mount.unwrap_or_default();
        if let Some(tool) = &self.config.tool {
            let g = tool.gravity_wrench(&mount.sensor_rotation(&r_tip), &self.gravity);
            for (i, gi) in g.iter().enumerate().take(M) {
                self.last_weight[i] = *gi;
            }
            unbiased -= self.last_weight;
        }
        if let Some(max) = self.config.max_force {
            let magnitude = unbiased.norm();
            if magnitude > max {
                return Err(Rejection::OverLimit { magnitude });
            }
        }
        let mut f = if self.config.mount.is_some() {
            let mut w = Wrench::zeros();
            for (wi, ui) in w.iter_mut().zip(unbiased.iter()) {
                *wi = *ui;
            }
            let tip = mount.to_tip_in_base(&w, &r_tip);
            let mut out = Vector::<M>::zeros();
            for (oi, ti) in out.iter_mut().zip(tip.iter()) {
                *oi = *ti;
            }
            out
        } else if self.config.rotation.is_some() {
            self.rotation * unbiased
        } else {
            unbiased
        };
        if let Some(tau) = self.filter_tau {
            if self.alpha_cache.0 != dt {
                self.alpha_cache = (dt, -(-dt / tau).exp_m1());
            }
            let alpha = self.alpha_cache.1;
            self.filtered += (f - self.filtered) * alpha;
            f = self.filtered;
        }
        if let Some(db) = &self.config.dead_band {
            for (fi, &w) in f.iter_mut().zip(db.iter()) {
                *fi = fi.signum() * (fi.abs() - w).max(0.0);
            }
        }
        if self.config.keep_axes.is_some() {
            f.component_mul_assign(&self.keep);
        }
        Ok(f)
    }
}
