//! Linear stability of the fixed-step solvers on a Cartesian impedance: will a step size `h`
//! integrate `M_x ẍ + D_x ẋ + K_x x = F` without blowing up?
//!
//! The impedance's free modes are the eigenvalues `λ` of its first-order form
//! `[ẋ; ẍ] = [[0, I], [−M⁻¹K, −M⁻¹D]] [x; ẋ]` (`2M` of them; `Re λ ≤ 0` for valid gains). One
//! step of an explicit Runge–Kutta method multiplies a mode by its stability function
//! `R(hλ)`, a polynomial; the step is linearly stable when `|R(hλ)| ≤ 1` for every mode. `R` is
//! computed here by taking one step of the solver itself on the test equation `y' = λy`, so
//! it is the solver's own, whatever its tableau. The joint models linearise to the same modes
//! at equilibrium, so the same limit applies to them near it.

use super::Solver;
use crate::{CartesianGains, Result, Vector};
use nalgebra::{Complex, DMatrix};

/// What [`check`] found for a solver, a step and a set of gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityCheck {
    /// The largest step \[s\] with `|R(hλ)| ≤ 1` for every mode (`+∞` when no mode limits
    /// it, `0` when none is stable, e.g. an undamped mode under `ode1`).
    pub step_limit: f64,
    /// `max |R(hλ)|` over the modes at the step asked for: at most 1 when stable; each step
    /// multiplies the fastest-growing mode by this much.
    pub amplification: f64,
    /// The mode that sets [`StabilityCheck::step_limit`]: `(Re λ, Im λ)` \[1/s\].
    pub limiting_mode: (f64, f64),
}

impl StabilityCheck {
    /// `true` when the step is within the linear stability limit.
    #[must_use]
    pub fn is_stable(&self) -> bool {
        self.amplification <= 1.0 + 1e-9
    }

    /// How much the fastest-growing mode grows over `steps` steps, `amplificationˢᵗᵉᵖˢ`
    /// (`+∞` on overflow); 1 or less when stable.
    #[must_use]
    pub fn growth_over(&self, steps: u64) -> f64 {
        if self.amplification <= 1.0 {
            return 1.0;
        }
        (steps as f64 * self.amplification.ln()).exp()
    }
}

/// `|R(z)|` for `z = (re, im)`: the modulus of one step of `solver` with `h = 1` on
/// `y' = z y` from `y = 1`.
#[must_use]
pub fn amplification(solver: Solver, z: (f64, f64)) -> f64 {
    struct Test((f64, f64));
    impl super::OdeSystem for Test {
        type State = Vector<2>;
        fn derivative(&self, _t: f64, y: &Vector<2>) -> Result<Vector<2>> {
            let (a, b) = self.0;
            Ok(Vector::<2>::new(a * y[0] - b * y[1], b * y[0] + a * y[1]))
        }
    }
    match solver.step(&Test(z), 0.0, &Vector::<2>::new(1.0, 0.0), 1.0) {
        Ok(y) => y.norm(),
        Err(_) => f64::INFINITY,
    }
}

/// The free modes of the impedance `gains`: the `2M` eigenvalues `(Re λ, Im λ)` \[1/s\] of
/// its first-order form.
#[must_use]
pub fn impedance_modes<const M: usize>(gains: &CartesianGains<M>) -> Vec<(f64, f64)> {
    let minv = gains.mass_inverse();
    let (mk, md) = (minv * gains.stiffness(), minv * gains.damping());
    let a = DMatrix::<f64>::from_fn(2 * M, 2 * M, |r, c| match (r < M, c < M) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(c - M == r)),
        (false, true) => -mk[(r - M, c)],
        (false, false) => -md[(r - M, c - M)],
    });
    let ev: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    ev.iter().map(|z| (z.re, z.im)).collect()
}

/// The largest `h` \[s\] with `|R(hλ)| ≤ 1` on the ray of the mode `λ` (`+∞` for `λ = 0`).
fn ray_limit(solver: Solver, (re, im): (f64, f64)) -> f64 {
    let r = re.hypot(im);
    if r == 0.0 {
        return f64::INFINITY;
    }
    let stable = |s: f64| amplification(solver, (s * re / r, s * im / r)) <= 1.0 + 1e-12;
    // Every explicit method's region lies within |z| ≤ 8; scan for its first exit, then bisect.
    let n = 800;
    let mut prev = 0.0;
    for k in 1..=n {
        let s = 8.0 * k as f64 / n as f64;
        if !stable(s) {
            let (mut lo, mut hi) = (prev, s);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if stable(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return lo / r;
        }
        prev = s;
    }
    8.0 / r
}

/// The linear stability of `solver` with step `h` \[s\] on the impedance `gains`.
#[must_use]
pub fn check<const M: usize>(solver: Solver, h: f64, gains: &CartesianGains<M>) -> StabilityCheck {
    let mut out = StabilityCheck {
        step_limit: f64::INFINITY,
        amplification: 0.0,
        limiting_mode: (0.0, 0.0),
    };
    for mode in impedance_modes(gains) {
        let limit = ray_limit(solver, mode);
        if limit < out.step_limit {
            out.step_limit = limit;
            out.limiting_mode = mode;
        }
        out.amplification = out
            .amplification
            .max(amplification(solver, (h * mode.0, h * mode.1)));
    }
    out
}
