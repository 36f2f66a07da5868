//! One run of the experiment: the planar closed loop of [`impmap_sim::planar`] (operator,
//! sensor, admittance controller, robot and CIC twin, one control period at a time), stepped
//! here into a [`RunSeries`].
//!
//! Sample `k + 1` records `θ(t_{k+1})`, the command, `X_twin(t_{k+1})` and the force `f_k`
//! that was held over the cycle ending at `t_{k+1}` (sample 0: the rest state, no force).
//! Every vector is allocated before the loop; the loop itself allocates nothing.

use super::config::Experiment;
use crate::record::{row_major, FailureRecord};
use impmap::control::{Mode, Status};
use impmap::mapping::{map_to_joint, JointStiffness, Method};
use impmap::plant::PlantKind;
use impmap::robot::{PlanarArm, SerialChain, TaskPose};
use impmap::Vector;
use impmap_sim::operator::{ForceSensor, Hand};
pub use impmap_sim::planar::ForceSource;
use impmap_sim::planar::{PlanarLoop, PlanarLoopConfig, PlanarPlant, PlanarSample};
use std::time::{Duration, Instant};

/// Full-rate record of one run: sample `i` at `t_i = i T`, `i = 0 … cycles` (see the module
/// docs for what each sample holds). Positions in the base frame.
#[derive(Debug, Clone)]
pub struct RunSeries {
    /// What the controller integrated.
    pub mode: Mode,
    /// Sample times [s].
    pub t: Vec<f64>,
    /// Raw sensor reading held over the cycle ending at `t_i` [N] (sample 0: zero).
    pub force_raw: Vec<[f64; 2]>,
    /// Processed force the controller used over that cycle [N] (sample 0: zero).
    pub force: Vec<[f64; 2]>,
    /// Joint position command `θ_cmd(t_i)` [rad].
    pub q_cmd: Vec<[f64; 2]>,
    /// Joint velocity command [rad/s].
    pub qd_cmd: Vec<[f64; 2]>,
    /// Joint acceleration command [rad/s²].
    pub qdd_cmd: Vec<[f64; 2]>,
    /// Measured joint positions `θ(t_i)` [rad].
    pub q: Vec<[f64; 2]>,
    /// Actual end-effector position `X(θ)` [m].
    pub x: Vec<[f64; 2]>,
    /// Commanded end-effector position `X(θ_cmd)` [m].
    pub x_cmd: Vec<[f64; 2]>,
    /// The CIC twin's end-effector position `X₀ + Xₑ` [m].
    pub x_twin: Vec<[f64; 2]>,
    /// The controller's status bits of the cycle ending at `t_i` (see
    /// [`impmap::control::Status::bits`]).
    pub status: Vec<u16>,
    /// `Some` when the plant diverged; the series end there.
    pub failure: Option<FailureRecord>,
    /// First held cycle: its end time [s] and flags.
    pub first_hold: Option<(f64, Status)>,
    /// Cycles held, and cycles with a saturated velocity or acceleration command.
    pub held_cycles: usize,
    /// Cycles whose command was velocity- or acceleration-limited.
    pub limited_cycles: usize,
    /// Plant periods in which a motor hit its torque limit.
    pub torque_saturated_periods: usize,
    /// Wall time of the loop alone.
    pub integration: Duration,
}

impl RunSeries {
    fn with_capacity(mode: Mode, n: usize) -> Self {
        Self {
            mode,
            t: Vec::with_capacity(n),
            force_raw: Vec::with_capacity(n),
            force: Vec::with_capacity(n),
            q_cmd: Vec::with_capacity(n),
            qd_cmd: Vec::with_capacity(n),
            qdd_cmd: Vec::with_capacity(n),
            q: Vec::with_capacity(n),
            x: Vec::with_capacity(n),
            x_cmd: Vec::with_capacity(n),
            x_twin: Vec::with_capacity(n),
            status: Vec::with_capacity(n),
            failure: None,
            first_hold: None,
            held_cycles: 0,
            limited_cycles: 0,
            torque_saturated_periods: 0,
            integration: Duration::ZERO,
        }
    }

    /// Appends one sample of the closed loop.
    pub fn push(&mut self, s: &PlanarSample) {
        self.t.push(s.t);
        self.force_raw.push(pair(&s.force_raw));
        self.force.push(pair(&s.force));
        self.q_cmd.push(pair(&s.q_cmd));
        self.qd_cmd.push(pair(&s.qd_cmd));
        self.qdd_cmd.push(pair(&s.qdd_cmd));
        self.q.push(pair(&s.q));
        self.x.push(pair(&s.x));
        self.x_cmd.push(pair(&s.x_cmd));
        self.x_twin.push(pair(&s.x_twin));
        self.status.push(s.status.bits());
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the series holds no sample.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Drops every sample but the last (the counters, failure and first hold stay): what a
    /// streamed run keeps after handing its samples on ([`run_mode_streamed`]).
    pub fn keep_last(&mut self) {
        fn last<T>(v: &mut Vec<T>) {
            let n = v.len();
            if n > 1 {
                v.drain(..n - 1);
            }
        }
        last(&mut self.t);
        last(&mut self.force_raw);
        last(&mut self.force);
        last(&mut self.q_cmd);
        last(&mut self.qd_cmd);
        last(&mut self.qdd_cmd);
        last(&mut self.q);
        last(&mut self.x);
        last(&mut self.x_cmd);
        last(&mut self.x_twin);
        last(&mut self.status);
    }

    /// Appends sample `i` of `other` (a run of the same mode) to this series; the counters,
    /// failure and first hold are left as they are. What a streamed run keeps for its figures.
    pub fn push_sample_of(&mut self, other: &RunSeries, i: usize) {
        self.t.push(other.t[i]);
        self.force_raw.push(other.force_raw[i]);
        self.force.push(other.force[i]);
        self.q_cmd.push(other.q_cmd[i]);
        self.qd_cmd.push(other.qd_cmd[i]);
        self.qdd_cmd.push(other.qdd_cmd[i]);
        self.q.push(other.q[i]);
        self.x.push(other.x[i]);
        self.x_cmd.push(other.x_cmd[i]);
        self.x_twin.push(other.x_twin[i]);
        self.status.push(other.status[i]);
    }

    /// An empty series of `mode` with room for `n` samples and no counters.
    #[must_use]
    pub fn empty(mode: Mode, n: usize) -> Self {
        Self::with_capacity(mode, n)
    }

    /// Takes the counters, failure, first hold and integration time of `run` (the samples
    /// are left as they are).
    pub fn take_counters_of(&mut self, run: &RunSeries) {
        self.failure.clone_from(&run.failure);
        self.first_hold = run.first_hold;
        self.held_cycles = run.held_cycles;
        self.limited_cycles = run.limited_cycles;
        self.torque_saturated_periods = run.torque_saturated_periods;
        self.integration = run.integration;
    }

    /// Actual error against the twin, `X(θ) − X_twin` [m], at sample `i`.
    #[must_use]
    pub fn error(&self, i: usize) -> [f64; 2] {
        deviation(self.x[i], self.x_twin[i])
    }

    /// Command-level error against the twin, `X(θ_cmd) − X_twin` [m] (the mapping alone).
    #[must_use]
    pub fn command_error(&self, i: usize) -> [f64; 2] {
        deviation(self.x_cmd[i], self.x_twin[i])
    }

    /// The method's joint impedance `(K_θ or K'_θ, D_θ, M_θ)` at sample `i`, evaluated at the
    /// command `(θ_cmd, θ̇_cmd)` and the processed force, each row-major; `None` in CIC mode.
    #[must_use]
    pub fn impedance<R: SerialChain<2, 2>>(
        &self,
        i: usize,
        robot: &R,
        gains: &impmap::CartesianImpedance<2>,
    ) -> Option<[[f64; 4]; 3]> {
        let Mode::Joint(method) = self.mode else {
            return None;
        };
        let v = |a: [f64; 2]| Vector::<2>::new(a[0], a[1]);
        let kin = robot.kinematic_state(&v(self.q_cmd[i]), &v(self.qd_cmd[i]), &v(self.force[i]));
        let imp = map_to_joint(method, &kin, gains);
        let k = match imp.stiffness {
            JointStiffness::Joint(k) | JointStiffness::Quasi(k) => k,
        };
        Some([row_major(&k), row_major(&imp.damping), row_major(&imp.mass)])
    }
}

/// The task deviation `x ⊖ x0` of the planar arm's poses ([`TaskPose::deviation_from`]).
fn deviation(x: [f64; 2], x0: [f64; 2]) -> [f64; 2] {
    let v = |a: [f64; 2]| Vector::<2>::new(a[0], a[1]);
    pair(&v(x).deviation_from(&v(x0)))
}

fn pair(v: &Vector<2>) -> [f64; 2] {
    [v[0], v[1]]
}

/// The closed loop's plant, as the experiment's plant settings say.
///
/// # Errors
/// Only for an experiment that bypassed validation.
pub fn plant_for(exp: &Experiment) -> impmap::Result<PlanarPlant> {
    let p = &exp.plant;
    Ok(match p.kind {
        PlantKind::Ideal => PlanarPlant::Ideal,
        PlantKind::Dynamic => PlanarPlant::Dynamic {
            params: p.params,
            controller: exp.position_controller()?,
            solver: p.timing.solver,
            plant_step: p.timing.plant_step,
            steps_per_period: p.steps_per_period,
        },
    })
}

/// The closed loop of one run of `exp` in `mode`, reading from `source`.
///
/// # Errors
/// Only for an experiment that bypassed validation.
pub fn loop_config<'a>(
    exp: &Experiment,
    mode: Mode,
    source: ForceSource<'a>,
) -> impmap::Result<PlanarLoopConfig<'a, PlanarArm<2>>> {
    Ok(PlanarLoopConfig {
        controller: exp.controller_config(mode),
        control_period: exp.control_period(),
        plant: plant_for(exp)?,
        source,
    })
}

/// Runs `mode` through the controller and the robot for `cycles` control periods, reading
/// the force from `source`.
///
/// # Errors
/// [`impmap::Error`] when the controller or the robot cannot be built (only for an
/// experiment that bypassed validation). A diverging plant is not an error: it ends the
/// series and is reported in [`RunSeries::failure`].
pub fn run_mode(
    exp: &Experiment,
    mode: Mode,
    source: ForceSource<'_>,
    cycles: usize,
    progress: &mut dyn FnMut(u64),
) -> impmap::Result<RunSeries> {
    run_mode_with(exp, mode, source, cycles, progress, None)
}

/// Samples a streamed run holds before it hands them on.
pub const STREAM_CHUNK: usize = 4096;

/// [`run_mode`] with memory that stays flat whatever the number of cycles: every
/// [`STREAM_CHUNK`] samples, `take(series)` is handed the series, whose samples but the last
/// it consumes (writes, folds into statistics); the series then keeps only its last sample.
/// The returned series holds the samples not handed on yet (at least the last), and the
/// run's counters; its `integration` excludes the time spent in `take`.
///
/// # Errors
/// As [`run_mode`].
pub fn run_mode_streamed(
    exp: &Experiment,
    mode: Mode,
    source: ForceSource<'_>,
    cycles: usize,
    progress: &mut dyn FnMut(u64),
    take: &mut dyn FnMut(&RunSeries),
) -> impmap::Result<RunSeries> {
    run_mode_with(exp, mode, source, cycles, progress, Some(take))
}

fn run_mode_with(
    exp: &Experiment,
    mode: Mode,
    source: ForceSource<'_>,
    cycles: usize,
    progress: &mut dyn FnMut(u64),
    mut take: Option<&mut dyn FnMut(&RunSeries)>,
) -> impmap::Result<RunSeries> {
    let mut handing = Duration::ZERO;
    let mut sim = PlanarLoop::new(loop_config(exp, mode, source)?)?;
    let capacity = if take.is_some() {
        STREAM_CHUNK + 1
    } else {
        cycles + 1
    };
    let mut rec = RunSeries::with_capacity(mode, capacity);
    rec.push(&sim.initial_sample());
    let started = Instant::now();
    for k in 0..cycles {
        if k % PROGRESS_EVERY == 0 {
            progress(k as u64);
        }
        let stepped = sim.step();
        let e = sim.events();
        rec.held_cycles = e.held_cycles as usize;
        rec.first_hold = e.first_hold;
        rec.limited_cycles = e.limited_cycles as usize;
        rec.torque_saturated_periods = e.torque_saturated_periods as usize;
        match stepped {
            Ok(s) => rec.push(&s),
            Err(f) => {
                rec.failure = Some(FailureRecord {
                    time: f.time,
                    reason: f.to_string(),
                });
                break;
            }
        }
        if let Some(take) = take.as_mut() {
            if rec.len() > STREAM_CHUNK {
                let t_hand = Instant::now();
                take(&rec);
                rec.keep_last();
                handing += t_hand.elapsed();
            }
        }
    }
    rec.integration = started.elapsed().saturating_sub(handing);
    progress(cycles as u64);
    Ok(rec)
}

/// Control cycles between two progress reports of [`run_mode`].
const PROGRESS_EVERY: usize = 1000;

/// Every method of the experiment, one after another, each with its own operator and a
/// sensor started from the same seed.
///
/// # Errors
/// As [`run_mode`].
pub fn run_experiment(exp: &Experiment) -> impmap::Result<Vec<RunSeries>> {
    run_experiment_observed(exp, &mut |_| {})
}

/// [`run_experiment`], calling `progress(control cycles done over every run)` as it goes
/// (the total is [`Experiment::cycles`] times the number of methods).
///
/// # Errors
/// As [`run_mode`].
pub fn run_experiment_observed(
    exp: &Experiment,
    progress: &mut dyn FnMut(u64),
) -> impmap::Result<Vec<RunSeries>> {
    let cycles = exp.cycles();
    exp.methods
        .iter()
        .enumerate()
        .map(|(i, &m)| {
            let source = ForceSource::Operator {
                hand: Hand::new(exp.hand),
                sensor: ForceSensor::new(exp.sensor),
            };
            let offset = (i * cycles) as u64;
            run_mode(exp, Mode::Joint(m), source, cycles, &mut |done| {
                progress(offset + done)
            })
        })
        .collect()
}

/// Label of a mode (`SMM`, `CCT`, `LDMM`, `CIC`).
#[must_use]
pub fn mode_label(mode: Mode) -> &'static str {
    match mode {
        Mode::Joint(m) => m.label(),
        Mode::Cic => "CIC",
    }
}

/// Lower-case name of a mode (`smm`, …, `cic`).
#[must_use]
pub fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Joint(m) => m.name(),
        Mode::Cic => "cic",
    }
}

/// The method of a joint mode.
#[must_use]
pub fn mode_method(mode: Mode) -> Option<Method> {
    match mode {
        Mode::Joint(m) => Some(m),
        Mode::Cic => None,
    }
}
