//! The closed loop in the browser: the planar loop of `impmap_sim::planar` (operator's hand →
//! force sensor → admittance controller → arm → CIC twin) built from the explorer's state and
//! stepped a few cycles per call, so the page can animate it.
//!
//! The loop is the one `impmap experiment` runs on an ideal plant (the arm follows the command
//! exactly), with the explorer's robot, gains, equilibrium θ₀, solver and singularity
//! threshold. What the explorer's state has no control for comes from [`LoopOptions`], whose
//! every key defaults to the value of the experiment file embedded in `impmap`
//! (`scenarios/paper-experiment.toml`): the operator's hand, the force sensor, the control
//! period, the controller's force processing and joint command limits.

use crate::state::{field_of, validate, State, StateError};
use impmap::control::{ControllerConfig, Limits, Mode, SensorConfig};
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::Vector;
use impmap_sim::operator::{ForceSensor, Hand, HandParams, SensorParams};
use impmap_sim::planar::{ForceSource, PlanarLoop, PlanarLoopConfig, PlanarPlant, PlanarSample};
use serde::Deserialize;

/// Columns of one sample in [`ClosedLoop::step`]'s output, in order: time `t` \[s\], the
/// processed force `f_k` the controller used over the cycle \[N\], the commanded tip
/// `X(θ_cmd)`, the CIC twin's tip `X₀ ⊕ Xₑ` and the arm's tip `X(θ)` \[m\], base frame, and
/// the controller's status bits.
pub const COLUMNS: [&str; 10] = [
    "t", "force_x", "force_y", "cmd_x", "cmd_y", "twin_x", "twin_y", "tip_x", "tip_y", "status",
];

/// Most cycles one call of [`ClosedLoop::step`] runs (10 s of the default 1 ms period), so a
/// page never stalls on one call.
pub const MAX_CYCLES_PER_CALL: usize = 10_000;

/// The operator's hand ([`HandParams`]); an absent key takes the embedded experiment's value.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HandOptions {
    /// Push direction `[ux, uy]`, a unit vector, base frame (default `[0, -1]`).
    pub direction: [f64; 2],
    /// Stiffness along the push \[N/m\] (default 300).
    pub stiffness: f64,
    /// Damping along the push \[N·s/m\] (default 15).
    pub damping: f64,
    /// Stiffness across the push \[N/m\] (default 40).
    pub lateral_stiffness: f64,
    /// Damping across the push \[N·s/m\] (default 4).
    pub lateral_damping: f64,
    /// Time the reach starts \[s\] (default 1).
    pub start: f64,
    /// Duration of the reach \[s\] (default 3).
    pub reach_time: f64,
    /// Distance the hand's target travels along the push \[m\] (default 0.2).
    pub reach: f64,
    /// Duration of the hold \[s\] (default 5).
    pub hold_time: f64,
    /// Duration of the release \[s\] (default 1.5).
    pub release_time: f64,
    /// How far behind the contact point the target ends \[m\] (default 0.05).
    pub retract: f64,
}

impl Default for HandOptions {
    /// The `[operator]` table of the embedded experiment.
    fn default() -> Self {
        Self {
            direction: [0.0, -1.0],
            stiffness: 300.0,
            damping: 15.0,
            lateral_stiffness: 40.0,
            lateral_damping: 4.0,
            start: 1.0,
            reach_time: 3.0,
            reach: 0.2,
            hold_time: 5.0,
            release_time: 1.5,
            retract: 0.05,
        }
    }
}

impl HandOptions {
    /// As the sim crate's parameters (validated when the loop is built).
    #[must_use]
    pub fn params(&self) -> HandParams {
        HandParams {
            direction: Vector::<2>::new(self.direction[0], self.direction[1]),
            stiffness: self.stiffness,
            damping: self.damping,
            lateral_stiffness: self.lateral_stiffness,
            lateral_damping: self.lateral_damping,
            start: self.start,
            reach_time: self.reach_time,
            reach: self.reach,
            hold_time: self.hold_time,
            release_time: self.release_time,
            retract: self.retract,
        }
    }
}

/// The force sensor ([`SensorParams`]): reading = force + bias + white Gaussian noise; an
/// absent key takes the embedded experiment's value.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorOptions {
    /// Bias `[bx, by]` \[N\] (default `[0.35, -0.6]`); the controller subtracts it.
    pub bias: [f64; 2],
    /// Per-axis noise standard deviation \[N\] (default `[0.15, 0.15]`).
    pub noise_std: [f64; 2],
    /// Seed of the noise generator (default 2017).
    pub seed: u64,
}

impl Default for SensorOptions {
    /// The `[sensor]` table of the embedded experiment.
    fn default() -> Self {
        Self {
            bias: [0.35, -0.6],
            noise_std: [0.15, 0.15],
            seed: 2017,
        }
    }
}

/// What the closed loop needs beyond the explorer's state, as the page sends it (JSON, every
/// key optional; `{}` is the embedded experiment's loop).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoopOptions {
    /// `"smm"`, `"cct"`, `"ldmm"` or `"cic"` (default `"ldmm"`).
    pub method: String,
    /// Control period `T` \[s\] (default 1e-3).
    pub control_period: f64,
    /// The operator's hand.
    pub hand: HandOptions,
    /// The force sensor.
    pub sensor: SensorOptions,
}

impl Default for LoopOptions {
    fn default() -> Self {
        Self {
            method: "ldmm".into(),
            control_period: 1e-3,
            hand: HandOptions::default(),
            sensor: SensorOptions::default(),
        }
    }
}

impl LoopOptions {
    /// Reads options from JSON; an empty string is `{}`.
    ///
    /// # Errors
    /// On `loop` when the text cannot be read (an unknown key, a value of the wrong type).
    pub fn from_json(text: &str) -> Result<Self, StateError> {
        if text.trim().is_empty() {
            return Ok(Self::default());
        }
        serde_json::from_str(text).map_err(|e| StateError::new("loop", format!("cannot be read: {e}")))
    }
}

/// The controller mode named `name`.
///
/// # Errors
/// On `loop.method` when the name is unknown.
pub fn mode_named(name: &str) -> Result<Mode, StateError> {
    if name == "cic" {
        return Ok(Mode::Cic);
    }
    Method::ALL
        .into_iter()
        .find(|m| m.name() == name)
        .map(Mode::Joint)
        .ok_or_else(|| {
            StateError::new(
                "loop.method",
                format!("unknown method `{name}`; valid methods: smm, cct, ldmm, cic"),
            )
        })
}

/// The loop's configuration for the explorer's `state` and `options`: the state's robot,
/// gains, θ₀, solver and singularity threshold; the experiment's force processing (the
/// sensor's bias subtracted, a 20 Hz low-pass, only the y axis kept, readings above 150 N
/// refused) and limits (3 rad/s, 100 rad/s²); an ideal plant.
///
/// # Errors
/// The first offending value of the state (its explorer field) or of the options
/// (`loop.method`, `loop`); the loop's own checks run in [`PlanarLoop::new`].
pub fn loop_config(
    state: &State,
    options: &LoopOptions,
) -> Result<PlanarLoopConfig<'static, PlanarArm<2>>, StateError> {
    let setup = validate(state)?;
    let mode = mode_named(&options.method)?;
    let mut cfg = ControllerConfig::new(setup.arm, mode, setup.gains, setup.equilibrium);
    cfg.solver = setup.solver;
    cfg.singularity_threshold = setup.singularity_threshold;
    let bias = Vector::<2>::new(options.sensor.bias[0], options.sensor.bias[1]);
    cfg.sensor = SensorConfig {
        bias: Some(bias),
        cutoff_hz: Some(20.0),
        keep_axes: Some([false, true]),
        max_force: Some(150.0),
        ..SensorConfig::default()
    };
    cfg.limits = Limits {
        max_velocity: Some(Vector::<2>::new(3.0, 3.0)),
        max_acceleration: Some(Vector::<2>::new(100.0, 100.0)),
    };
    // As `impmap experiment`: a cycle is never longer than the control period.
    if options.control_period.is_finite() {
        cfg.max_dt = cfg.max_dt.max(2.0 * options.control_period);
    }
    let sensor = SensorParams {
        bias,
        noise_std: Vector::<2>::new(options.sensor.noise_std[0], options.sensor.noise_std[1]),
        seed: options.sensor.seed,
    };
    Ok(PlanarLoopConfig {
        controller: cfg,
        control_period: options.control_period,
        plant: PlanarPlant::Ideal,
        source: ForceSource::Operator {
            hand: Hand::new(options.hand.params()),
            sensor: ForceSensor::new(sensor),
        },
    })
}

/// [`loop_config`], built into a loop at rest at θ₀.
///
/// # Errors
/// As [`loop_config`], and the loop's own checks on `loop.<key>` (`loop.control_period`,
/// `loop.hand.stiffness`, `loop.sensor.noise_std`, …).
pub fn build(state: &State, options: &LoopOptions) -> Result<PlanarLoop<'static, PlanarArm<2>>, StateError> {
    let cfg = loop_config(state, options)?;
    PlanarLoop::new(cfg).map_err(|e| {
        let message = match &e {
            impmap::Error::InvalidParameter { reason, .. } => reason.clone(),
            other => other.to_string(),
        };
        StateError::new(field_of(&e, "loop"), message)
    })
}

/// Appends `s` to `out` in the order of [`COLUMNS`].
pub fn push_sample(out: &mut Vec<f64>, s: &PlanarSample) {
    out.extend_from_slice(&[
        s.t,
        s.force[0],
        s.force[1],
        s.x_cmd[0],
        s.x_cmd[1],
        s.x_twin[0],
        s.x_twin[1],
        s.x[0],
        s.x[1],
        f64::from(s.status.bits()),
    ]);
}

/// The closed loop the page steps: [`ClosedLoop::start`] builds it, [`ClosedLoop::step`]
/// advances it.
#[derive(Default)]
pub struct ClosedLoop {
    sim: Option<PlanarLoop<'static, PlanarArm<2>>>,
}

impl ClosedLoop {
    /// A handle with no loop yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Builds the loop of `state_json` and `options_json` (see [`LoopOptions`]) at rest,
    /// replacing the current one, and returns its sample 0 (row of [`COLUMNS`]).
    ///
    /// # Errors
    /// The first offending value; the current loop is then kept.
    pub fn start(&mut self, state_json: &str, options_json: &str) -> Result<Vec<f64>, StateError> {
        let state = State::from_json(state_json)?;
        let options = LoopOptions::from_json(options_json)?;
        let sim = build(&state, &options)?;
        let mut row = Vec::with_capacity(COLUMNS.len());
        push_sample(&mut row, &sim.initial_sample());
        self.sim = Some(sim);
        Ok(row)
    }

    /// Up to `cycles` (at most [`MAX_CYCLES_PER_CALL`]) control cycles: their samples, one
    /// row of [`COLUMNS`] after another. Fewer rows when the loop stops (see
    /// [`ClosedLoop::failure`]), none before [`ClosedLoop::start`].
    #[must_use]
    pub fn step(&mut self, cycles: usize) -> Vec<f64> {
        let Some(sim) = self.sim.as_mut() else {
            return Vec::new();
        };
        let n = cycles.min(MAX_CYCLES_PER_CALL);
        let mut out = Vec::with_capacity(n * COLUMNS.len());
        for _ in 0..n {
            match sim.step() {
                Ok(s) => push_sample(&mut out, &s),
                Err(_) => break,
            }
        }
        out
    }

    /// Why the loop stopped, if it did.
    #[must_use]
    pub fn failure(&self) -> Option<String> {
        self.sim
            .as_ref()
            .and_then(|s| s.failure())
            .map(ToString::to_string)
    }

    /// Control cycles done since [`ClosedLoop::start`].
    #[must_use]
    pub fn cycles(&self) -> usize {
        self.sim.as_ref().map_or(0, PlanarLoop::cycles)
    }
}
