//! Fixed-step explicit Runge–Kutta solvers with Simulink's names and semantics:
//! `ode1` (Euler), `ode2` (Heun), `ode3` (Bogacki–Shampine), `ode4` (classical RK4) and `ode5`
//! (Dormand–Prince, fixed step). Each stage evaluates the system at its own time
//! `t + cᵢ h`, so a time-varying force is sampled where the method expects it. A step works
//! on `Copy` states on the stack and allocates nothing. [`so3`] runs the same solvers on
//! `Rᴰ × SO(3)` (Runge–Kutta–Munthe-Kaas), for rotations.

pub mod so3;
pub mod stability;

use crate::{Error, Result, Vector};
use std::fmt;
use std::ops::{Add, Mul};

/// A state an explicit solver can advance: a small `Copy` value with `y + h·k`.
pub trait OdeState: Copy + Add<Output = Self> + Mul<f64, Output = Self> {
    /// The zero state.
    fn zero() -> Self;
    /// `true` when every component is finite.
    fn is_finite(&self) -> bool;
}

/// Position–velocity state `(p, v)` of a second-order system of dimension `D` (task
/// coordinates \[m\] and [m/s], or joint coordinates \[rad\] and [rad/s]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseState<const D: usize> {
    /// Position (deviation from equilibrium for task-space laws; absolute for joint laws).
    pub pos: Vector<D>,
    /// Velocity.
    pub vel: Vector<D>,
}

impl<const D: usize> PhaseState<D> {
    /// A state from position and velocity.
    #[must_use]
    pub const fn new(pos: Vector<D>, vel: Vector<D>) -> Self {
        Self { pos, vel }
    }
}

impl<const D: usize> Add for PhaseState<D> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            pos: self.pos + o.pos,
            vel: self.vel + o.vel,
        }
    }
}

impl<const D: usize> Mul<f64> for PhaseState<D> {
    type Output = Self;
    #[inline]
    fn mul(self, h: f64) -> Self {
        Self {
            pos: self.pos * h,
            vel: self.vel * h,
        }
    }
}

impl<const D: usize> OdeState for PhaseState<D> {
    #[inline]
    fn zero() -> Self {
        Self {
            pos: Vector::zeros(),
            vel: Vector::zeros(),
        }
    }
    #[inline]
    fn is_finite(&self) -> bool {
        self.pos.iter().all(|v| v.is_finite()) && self.vel.iter().all(|v| v.is_finite())
    }
}

impl<const D: usize> OdeState for Vector<D> {
    #[inline]
    fn zero() -> Self {
        Vector::zeros()
    }
    #[inline]
    fn is_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

/// An ODE `ẏ = f(t, y)` whose right-hand side may fail (a singular pose, a non-finite value).
pub trait OdeSystem {
    /// The state type.
    type State: OdeState;
    /// `f(t, y)`.
    ///
    /// # Errors
    /// Whatever the model reports at this state.
    fn derivative(&self, t: f64, y: &Self::State) -> Result<Self::State>;
}

/// Fixed-step solver, named as in Simulink.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Solver {
    /// Forward Euler, order 1, one evaluation per step.
    Ode1,
    /// Heun's method, order 2, two evaluations.
    Ode2,
    /// Bogacki–Shampine, order 3, three evaluations (the paper's solver).
    #[default]
    Ode3,
    /// Classical Runge–Kutta, order 4, four evaluations.
    Ode4,
    /// Dormand–Prince, order 5, six evaluations.
    Ode5,
}

impl Solver {
    /// All solvers, lowest order first.
    pub const ALL: [Solver; 5] = [
        Solver::Ode1,
        Solver::Ode2,
        Solver::Ode3,
        Solver::Ode4,
        Solver::Ode5,
    ];

    /// Global order of accuracy.
    #[must_use]
    pub const fn order(self) -> u32 {
        match self {
            Solver::Ode1 => 1,
            Solver::Ode2 => 2,
            Solver::Ode3 => 3,
            Solver::Ode4 => 4,
            Solver::Ode5 => 5,
        }
    }

    /// Right-hand-side evaluations per step.
    #[must_use]
    pub const fn stages(self) -> usize {
        self.tableau().stages
    }

    /// The method's common name (`"Euler"`, `"Heun"`, `"Bogacki–Shampine"`, `"RK4"`,
    /// `"Dormand–Prince"`), for messages and reports.
    #[must_use]
    pub const fn label(self) -> &'static str {
        match self {
            Solver::Ode1 => "Euler",
            Solver::Ode2 => "Heun",
            Solver::Ode3 => "Bogacki–Shampine",
            Solver::Ode4 => "RK4",
            Solver::Ode5 => "Dormand–Prince",
        }
    }

    /// Simulink name (`"ode1"` … `"ode5"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Solver::Ode1 => "ode1",
            Solver::Ode2 => "ode2",
            Solver::Ode3 => "ode3",
            Solver::Ode4 => "ode4",
            Solver::Ode5 => "ode5",
        }
    }

    /// The times `t + cᵢ h` at which a step from `t` evaluates the right-hand side, computed
    /// exactly as the step computes them (so they compare equal bit for bit); entries past
    /// [`Solver::stages`] are unused.
    #[inline]
    pub(crate) fn stage_times(self, t: f64, h: f64) -> [f64; MAX_STAGES] {
        let c = &self.tableau().c;
        std::array::from_fn(|i| stage_time(c, i, t, h))
    }

    pub(crate) const fn tableau(self) -> &'static Tableau {
        match self {
            Solver::Ode1 => &ODE1,
            Solver::Ode2 => &ODE2,
            Solver::Ode3 => &ODE3,
            Solver::Ode4 => &ODE4,
            Solver::Ode5 => &ODE5,
        }
    }

    /// Advances `y` at time `t` by one step `h` \[s\] and returns `y(t + h)`.
    ///
    /// # Errors
    /// Any error of the system's right-hand side, or [`Error::NonFinite`] when the new state
    /// is not finite.
    #[inline]
    pub fn step<S: OdeSystem>(self, sys: &S, t: f64, y: &S::State, h: f64) -> Result<S::State> {
        self.step_from(sys, t, y, h, None)
    }

    /// As [`Solver::step`], with the first stage's derivative `k1 = f(t, y)` supplied by the
    /// caller instead of evaluated: every solver's first stage is at exactly `(t, y)`, so a
    /// caller that already knows `f(t, y)` (the comparison keeps the kinematics it computed
    /// at the end of the previous step) saves one evaluation. With `k1 = sys.derivative(t, y)`
    /// the result is bit for bit that of [`Solver::step`].
    ///
    /// # Errors
    /// As [`Solver::step`] (for the stages after the first).
    #[inline]
    pub fn step_with_first_derivative<S: OdeSystem>(
        self,
        sys: &S,
        t: f64,
        y: &S::State,
        h: f64,
        k1: &S::State,
    ) -> Result<S::State> {
        self.step_from(sys, t, y, h, Some(k1))
    }

    #[inline(always)]
    fn step_from<S: OdeSystem>(
        self,
        sys: &S,
        t: f64,
        y: &S::State,
        h: f64,
        k1: Option<&S::State>,
    ) -> Result<S::State> {
        let out = match self {
            Solver::Ode1 => rk_step::<S, 1>(&ODE1, sys, t, y, h, k1),
            Solver::Ode2 => rk_step::<S, 2>(&ODE2, sys, t, y, h, k1),
            Solver::Ode3 => rk_step::<S, 3>(&ODE3, sys, t, y, h, k1),
            Solver::Ode4 => rk_step::<S, 4>(&ODE4, sys, t, y, h, k1),
            Solver::Ode5 => rk_step::<S, 6>(&ODE5, sys, t, y, h, k1),
        }?;
        if out.is_finite() {
            Ok(out)
        } else {
            Err(Error::NonFinite { what: "state" })
        }
    }
}

impl fmt::Display for Solver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Largest number of stages of any solver (ode5's six).
pub(crate) const MAX_STAGES: usize = 6;

/// Butcher tableau of an explicit method (`a` strictly lower triangular).
pub(crate) struct Tableau {
    pub(crate) stages: usize,
    pub(crate) a: [[f64; MAX_STAGES]; MAX_STAGES],
    pub(crate) b: [f64; MAX_STAGES],
    pub(crate) c: [f64; MAX_STAGES],
}

const Z: [f64; MAX_STAGES] = [0.0; MAX_STAGES];

const ODE1: Tableau = Tableau {
    stages: 1,
    a: [Z; MAX_STAGES],
    b: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    c: Z,
};

const ODE2: Tableau = Tableau {
    stages: 2,
    a: [Z, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], Z, Z, Z, Z],
    b: [0.5, 0.5, 0.0, 0.0, 0.0, 0.0],
    c: [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
};

const ODE3: Tableau = Tableau {
    stages: 3,
    a: [
        Z,
        [0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.75, 0.0, 0.0, 0.0, 0.0],
        Z,
        Z,
        Z,
    ],
    b: [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0, 0.0, 0.0],
    c: [0.0, 0.5, 0.75, 0.0, 0.0, 0.0],
};

const ODE4: Tableau = Tableau {
    stages: 4,
    a: [
        Z,
        [0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        Z,
        Z,
    ],
    b: [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0, 0.0, 0.0],
    c: [0.0, 0.5, 0.5, 1.0, 0.0, 0.0],
};

// Dormand–Prince 5(4); the fixed-step solver uses the 5th-order weights, whose seventh (FSAL)
// weight is zero, so six evaluations suffice.
const ODE5: Tableau = Tableau {
    stages: 6,
    a: [
        Z,
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
        ],
    ],
    b: [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
    c: [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0],
};

/// Time of stage `i` of a step `h` from `t`: `t + cᵢ h`.
#[inline(always)]
pub(crate) fn stage_time(c: &[f64; MAX_STAGES], i: usize, t: f64, h: f64) -> f64 {
    t + c[i] * h
}

/// One explicit Runge–Kutta step with the first `STAGES` stages of `tab`; the constant stage
/// count lets the compiler unroll the stage loops and drop the zero coefficients. `k1`, when
/// given, is the first stage's derivative `f(t, y)` (every tableau has `c₁ = 0`).
#[inline(always)]
fn rk_step<S: OdeSystem, const STAGES: usize>(
    tab: &Tableau,
    sys: &S,
    t: f64,
    y: &S::State,
    h: f64,
    k1: Option<&S::State>,
) -> Result<S::State> {
    debug_assert_eq!(STAGES, tab.stages);
    let mut k = [S::State::zero(); STAGES];
    let mut acc = *y;
    for i in 0..STAGES {
        let mut yi = *y;
        for (j, kj) in k.iter().enumerate().take(i) {
            let a = tab.a[i][j];
            if a != 0.0 {
                yi = yi + *kj * (h * a);
            }
        }
        k[i] = match k1 {
            Some(k1) if i == 0 => *k1,
            _ => sys.derivative(stage_time(&tab.c, i, t, h), &yi)?,
        };
        if tab.b[i] != 0.0 {
            acc = acc + k[i] * (h * tab.b[i]);
        }
    }
    Ok(acc)
}
