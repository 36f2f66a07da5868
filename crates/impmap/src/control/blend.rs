//! The gain blend: the gains in effect move toward the last target with a first-order filter,
//! so a gain change does not make the command jump.

use crate::CartesianGains;

/// A gain blend ends (the gains snap to the target) once `max |G − G_target|` is below this
/// fraction of `max(1, max |G_target|)`.
pub const BLEND_SNAP_TOL: f64 = 1e-10;

/// The gains in effect and the target they move toward (see
/// [`Controller::set_gains`](super::Controller::set_gains)). Per-cycle state of a controller;
/// the time constant `τ` is the controller model's.
#[derive(Debug, Clone, Copy)]
pub struct GainBlend<const M: usize> {
    current: CartesianGains<M>,
    target: CartesianGains<M>,
    blending: bool,
    /// `(dt, 1 − exp(−dt/τ))` of the last cycle, so a constant `dt` costs one `exp` in all.
    beta_cache: (f64, f64),
    /// Counts the changes of `current`, so a cache of anything computed with it can tell
    /// whether it is stale without comparing the gains.
    revision: u64,
}

/// Equal when the gains in effect, the target and the blending flag are (the revision and
/// the cached filter coefficient are bookkeeping).
impl<const M: usize> PartialEq for GainBlend<M> {
    fn eq(&self, other: &Self) -> bool {
        self.current == other.current && self.target == other.target && self.blending == other.blending
    }
}

impl<const M: usize> GainBlend<M> {
    /// At rest on `gains`: in effect and target, no blend running.
    #[must_use]
    #[inline]
    pub fn new(gains: CartesianGains<M>) -> Self {
        Self {
            current: gains,
            target: gains,
            blending: false,
            beta_cache: (f64::NAN, 0.0),
            revision: 0,
        }
    }
    /// The gains in effect.
    #[must_use]
    #[inline]
    pub fn current(&self) -> &CartesianGains<M> {
        &self.current
    }
    /// The target of the last [`GainBlend::set_target`].
    #[must_use]
    #[inline]
    pub fn target(&self) -> &CartesianGains<M> {
        &self.target
    }
    /// How many times the gains in effect have changed (a new value for every change).
    #[must_use]
    #[inline]
    pub fn revision(&self) -> u64 {
        self.revision
    }
    /// `true` while the gains in effect are still on their way to the target.
    #[must_use]
    #[inline]
    pub fn is_blending(&self) -> bool {
        self.blending
    }

    /// A new target; with `tau > 0` \[s\] the blend starts, else the gains switch at once.
    #[inline]
    pub fn set_target(&mut self, gains: CartesianGains<M>, tau: f64) {
        self.target = gains;
        if tau > 0.0 {
            self.blending = true;
        } else {
            self.current = gains;
            self.blending = false;
            self.revision += 1;
        }
    }

    /// Ends any blend with the target in effect.
    #[inline]
    pub fn settle(&mut self) {
        self.blending = false;
        self.current = self.target;
        self.revision += 1;
    }

    /// One cycle `dt` \[s\] of the filter `G ← G + (1 − exp(−dt/τ)) (G_target − G)`, snapping
    /// to the target within [`BLEND_SNAP_TOL`]. Does nothing when no blend runs.
    #[inline]
    pub fn advance(&mut self, dt: f64, tau: f64) {
        if !self.blending {
            return;
        }
        if self.beta_cache.0 != dt {
            self.beta_cache = (dt, -(-dt / tau).exp_m1());
        }
        let mut g = self.current;
        g.blend_toward(&self.target, self.beta_cache.1);
        let (a, t) = (g.impedance(), self.target.impedance());
        let scale = 1f64
            .max(t.mass.amax())
            .max(t.damping.amax())
            .max(t.stiffness.amax());
        let diff = (t.mass - a.mass)
            .amax()
            .max((t.damping - a.damping).amax())
            .max((t.stiffness - a.stiffness).amax());
        if diff <= BLEND_SNAP_TOL * scale {
            g = self.target;
            self.blending = false;
        }
        self.current = g;
        self.revision += 1;
    }
}
