//! A simulated serial robot of any joint count: the rigid-body dynamics of a [`Chain`] (from
//! its URDF inertials) with per-joint drives (armature, viscous and smoothed Coulomb friction),
//! effort limits, and a joint position controller at the control rate — the generic
//! counterpart of [`RobotSim`](super::RobotSim) for the planar 2R arm.
//!
//! ```text
//! (θ_cmd, θ̇_cmd, θ̈_cmd) ─► τ = M̂(θ)(θ̈_cmd + ω_n² e + 2ζω_n ė) + ĥ(θ, θ̇) + τ̂_f(θ̇) ─► clamp ±τ_max
//!      every control tick         (computed torque with gravity compensation, held)
//!  ─► (M(θ) + A) θ̈ = τ − h(θ, θ̇) − τ_f(θ̇)   integrated at the plant step, k steps per tick
//! ```
//!
//! `h = C θ̇ + g` are the non-linear effects (RNEA), `A = diag(armature)`,
//! `τ_f,i = bᵢ θ̇ᵢ + τ_c,i tanh(θ̇ᵢ / v_ε)`; `e = θ_cmd − θ`, `ė = θ̇_cmd − θ̇`. The controller's
//! model is the plant's own (a perfect model), so the only tracking error is that of holding
//! the torque over a control period. A torque that hits an effort limit is clamped and the
//! period counted ([`ChainPlant::saturated_periods`]). Every step is allocation-free.

use super::SimTiming;
use crate::error::FieldPath;
use crate::integrate::{OdeSystem, PhaseState};
use crate::robot::Chain;
use crate::{Error, Matrix, Result, Vector};

/// One joint's drive: reflected rotor inertia and friction.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChainDrive {
    /// Reflected rotor inertia added to the diagonal of `M` [kg·m²] (or \[kg\]); `≥ 0`.
    pub armature: f64,
    /// Viscous friction `b` [N·m·s/rad]; `≥ 0`.
    pub viscous: f64,
    /// Coulomb friction `τ_c` [N·m]; `≥ 0`.
    pub coulomb: f64,
}

/// What a [`ChainPlant`] simulates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainPlantConfig<const N: usize> {
    /// Per-joint drives.
    pub drives: [ChainDrive; N],
    /// Coulomb smoothing velocity `v_ε` [rad/s]; `> 0`.
    pub coulomb_smoothing: f64,
    /// Effort limits `τ_max` [N·m]; `None` takes the chain's own (from the URDF).
    pub effort_limits: Option<[f64; N]>,
    /// Gravity in base axes [m/s²].
    pub gravity: Vector<3>,
    /// Position-controller natural frequency `ω_n` [rad/s]; `> 0`.
    pub omega_n: f64,
    /// Position-controller damping ratio `ζ`; `> 0`.
    pub zeta: f64,
    /// Plant step, control period and solver.
    pub timing: SimTiming,
}

impl<const N: usize> ChainPlantConfig<N> {
    /// Frictionless, massless drives, the chain's effort limits, standard gravity,
    /// `ω_n = 50 rad/s`, `ζ = 1`, 1 kHz control over a 10 kHz `ode4` plant.
    #[must_use]
    pub fn ideal_drives() -> Self {
        Self {
            drives: [ChainDrive::default(); N],
            coulomb_smoothing: 0.01,
            effort_limits: None,
            gravity: crate::robot::GRAVITY,
            omega_n: 50.0,
            zeta: 1.0,
            timing: SimTiming::default(),
        }
    }
}

/// A joint command `(θ_cmd, θ̇_cmd, θ̈_cmd)` [rad, rad/s, rad/s²] (m for prismatic joints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainCommand<const N: usize> {
    /// Commanded positions.
    pub pos: Vector<N>,
    /// Commanded velocities.
    pub vel: Vector<N>,
    /// Commanded accelerations (feed-forward through `M(θ)`).
    pub acc: Vector<N>,
}

/// The simulated robot: a borrowed chain, its drives and controller, and the state.
#[derive(Debug, Clone)]
pub struct ChainPlant<'a, const N: usize> {
    chain: &'a Chain<N>,
    cfg: ChainPlantConfig<N>,
    limits: [f64; N],
    steps: usize,
    state: PhaseState<N>,
    time: f64,
    saturated: u64,
}

/// The plant's ODE over one control period, with the torque held.
struct Held<'a, const N: usize> {
    chain: &'a Chain<N>,
    cfg: &'a ChainPlantConfig<N>,
    tau: Vector<N>,
}

fn friction<const N: usize>(cfg: &ChainPlantConfig<N>, qd: &Vector<N>) -> Vector<N> {
    Vector::<N>::from_fn(|i, _| {
        let d = &cfg.drives[i];
        d.viscous * qd[i] + d.coulomb * (qd[i] / cfg.coulomb_smoothing).tanh()
    })
}

fn mass_with_armature<const N: usize>(
    chain: &Chain<N>,
    cfg: &ChainPlantConfig<N>,
    q: &Vector<N>,
) -> Matrix<N, N> {
    let mut m = chain.mass_matrix(q);
    for i in 0..N {
        m[(i, i)] += cfg.drives[i].armature;
    }
    m
}

impl<const N: usize> OdeSystem for Held<'_, N> {
    type State = PhaseState<N>;
    fn derivative(&self, _t: f64, y: &PhaseState<N>) -> Result<PhaseState<N>> {
        let rhs = self.tau
            - self.chain.nonlinear_effects(&y.pos, &y.vel, &self.cfg.gravity)
            - friction(self.cfg, &y.vel);
        let m = mass_with_armature(self.chain, self.cfg, &y.pos);
        let qdd = m.cholesky().ok_or(Error::SingularMass)?.solve(&rhs);
        Ok(PhaseState::new(y.vel, qdd))
    }
}

impl<'a, const N: usize> ChainPlant<'a, N> {
    /// The plant of `chain` at rest at `q0`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field: a negative or non-finite drive parameter
    /// (`drives[i].armature`, `.viscous`, `.coulomb`, `i` the 0-based joint), `coulomb_smoothing`, `omega_n`,
    /// `zeta`, an effort limit that is not `> 0` (`effort_limits[i]`), a non-finite `q0`, or
    /// the timing; [`Error::SingularMass`] when `M(θ₀)` is not positive definite (a moving body
    /// with no mass).
    pub fn new(chain: &'a Chain<N>, cfg: ChainPlantConfig<N>, q0: Vector<N>) -> Result<Self> {
        let bad = |field: FieldPath, reason: String| Err(Error::InvalidParameter { field, reason });
        for (i, d) in cfg.drives.iter().enumerate() {
            for (name, v) in [
                ("armature", d.armature),
                ("viscous", d.viscous),
                ("coulomb", d.coulomb),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    let field = FieldPath::key("drives").index(i).join(name);
                    return bad(field, format!("joint {}: {v}; must be finite and >= 0", i + 1));
                }
            }
        }
        for (name, v) in [
            ("coulomb_smoothing", cfg.coulomb_smoothing),
            ("omega_n", cfg.omega_n),
            ("zeta", cfg.zeta),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name.into(), format!("{v}; must be finite and > 0"));
            }
        }
        if cfg.gravity.iter().any(|v| !v.is_finite()) {
            return bad("gravity".into(), "must be finite [m/s²]".into());
        }
        let limits = cfg
            .effort_limits
            .unwrap_or_else(|| std::array::from_fn(|i| chain.joint_limits()[i].effort));
        for (i, &l) in limits.iter().enumerate() {
            if l.is_nan() || l <= 0.0 {
                return bad(
                    FieldPath::key("effort_limits").index(i),
                    format!("joint {}: {l}; must be > 0 (or +inf)", i + 1),
                );
            }
        }
        if q0.iter().any(|v| !v.is_finite()) {
            return bad("initial".into(), "joint positions must be finite".into());
        }
        let steps = cfg.timing.steps_per_period()?;
        if mass_with_armature(chain, &cfg, &q0).cholesky().is_none() {
            return Err(Error::SingularMass);
        }
        Ok(Self {
            chain,
            cfg,
            limits,
            steps,
            state: PhaseState::new(q0, Vector::zeros()),
            time: 0.0,
            saturated: 0,
        })
    }

    /// The joint state `(θ, θ̇)`.
    #[must_use]
    pub fn state(&self) -> &PhaseState<N> {
        &self.state
    }
    /// Simulated time \[s\].
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Control periods whose torque was clamped at an effort limit.
    #[must_use]
    pub fn saturated_periods(&self) -> u64 {
        self.saturated
    }
    /// The effort limits in force [N·m].
    #[must_use]
    pub fn effort_limits(&self) -> &[f64; N] {
        &self.limits
    }

    /// The controller's torque for `cmd` at the current state, before clamping.
    #[must_use]
    pub fn control_torque(&self, cmd: &ChainCommand<N>) -> Vector<N> {
        let (q, qd) = (&self.state.pos, &self.state.vel);
        let (kp, kd) = (
            self.cfg.omega_n * self.cfg.omega_n,
            2.0 * self.cfg.zeta * self.cfg.omega_n,
        );
        let a = cmd.acc + (cmd.pos - q) * kp + (cmd.vel - qd) * kd;
        mass_with_armature(self.chain, &self.cfg, q) * a
            + self.chain.nonlinear_effects(q, qd, &self.cfg.gravity)
            + friction(&self.cfg, qd)
    }

    /// One control period: the controller's torque for `cmd`, clamped at the effort limits
    /// and held while the plant is integrated over the period. Returns the torque applied.
    ///
    /// # Errors
    /// [`Error::NonFinite`] naming `command` for a non-finite command; any error of the plant's
    /// integration (a non-finite state, a singular mass matrix).
    pub fn step(&mut self, cmd: &ChainCommand<N>) -> Result<Vector<N>> {
        if cmd
            .pos
            .iter()
            .chain(cmd.vel.iter())
            .chain(cmd.acc.iter())
            .any(|v| !v.is_finite())
        {
            return Err(Error::NonFinite { what: "command" });
        }
        let mut tau = self.control_torque(cmd);
        let mut clamped = false;
        for i in 0..N {
            let l = self.limits[i];
            if tau[i].abs() > l {
                tau[i] = tau[i].clamp(-l, l);
                clamped = true;
            }
        }
        if clamped {
            self.saturated += 1;
        }
        let sys = Held {
            chain: self.chain,
            cfg: &self.cfg,
            tau,
        };
        let h = self.cfg.timing.plant_step;
        let mut y = self.state;
        for k in 0..self.steps {
            y = self
                .cfg
                .timing
                .solver
                .step(&sys, self.time + k as f64 * h, &y, h)?;
        }
        self.state = y;
        self.time += self.cfg.timing.control_period;
        Ok(tau)
    }

    /// Kinetic plus potential energy of the arm (rotors included) \[J\].
    #[must_use]
    pub fn energy(&self) -> f64 {
        let (q, qd) = (&self.state.pos, &self.state.vel);
        let rotors: f64 = (0..N)
            .map(|i| 0.5 * self.cfg.drives[i].armature * qd[i] * qd[i])
            .sum();
        self.chain.kinetic_energy(q, qd) + rotors + self.chain.potential_energy(q, &self.cfg.gravity)
    }
}
