//! `ClosedLoop`: the planar closed loop of `impmap_sim::planar` (operator's hand → force
//! sensor → admittance controller → arm → CIC twin), stepped from Python one control cycle at
//! a time, the loop `impmap experiment` runs.

use crate::arrays::{load, owned_out, state_arg};
use crate::controller::{parse_mode, parse_solver};
use crate::mapping::gains_arg;
use crate::robot::{robot_arg, Planar, RobotImpl};
use crate::{app_err, core_err, shape_err, ImpmapValueError};
use impmap::control::{ControllerConfig, Limits, Mode, SensorConfig};
use impmap::robot::PlanarArm;
use impmap::Vector;
use impmap_app::experiment::config::Experiment;
use impmap_sim::operator::{ForceSensor, Hand, HandParams, SensorParams};
use impmap_sim::planar::{ForceSource, PlanarLoop, PlanarLoopConfig, PlanarPlant, PlanarSample};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;

/// The columns of a record, in the order of `ClosedLoop.COLUMNS`; each `(n, 2)` but `t` and
/// `status` `(n,)`.
const COLUMNS: [&str; 11] = [
    "t",
    "force_raw",
    "force",
    "q_cmd",
    "qd_cmd",
    "qdd_cmd",
    "q",
    "x",
    "x_cmd",
    "x_twin",
    "status",
];

fn vec2(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector<2>> {
    let a = state_arg(obj, name, 2)?;
    if a.batch.is_some() {
        return Err(shape_err(format!("`{name}` must have shape (2,)")));
    }
    Ok(load::<2>(&a.rows(), 0))
}

fn opt_vec2(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<Vector<2>>> {
    obj.filter(|o| !o.is_none()).map(|o| vec2(o, name)).transpose()
}

/// The value of `key` in the dict `d` called `name`, or an error naming `name.key`.
fn item<'py>(d: &Bound<'py, PyDict>, name: &str, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| ImpmapValueError::new_err(format!("`{name}.{key}` is missing")))
}

fn number(d: &Bound<'_, PyDict>, name: &str, key: &str) -> PyResult<f64> {
    item(d, name, key)?
        .extract::<f64>()
        .map_err(|_| ImpmapValueError::new_err(format!("`{name}.{key}` must be a number")))
}

/// Refuses keys of `d` that are not in `known`, naming the first.
fn known_keys(d: &Bound<'_, PyDict>, name: &str, known: &[&str]) -> PyResult<()> {
    for k in d.keys() {
        let k: String = k.extract()?;
        if !known.contains(&k.as_str()) {
            return Err(ImpmapValueError::new_err(format!(
                "`{name}.{k}` is not a known key; expected one of {known:?}"
            )));
        }
    }
    Ok(())
}

const HAND_KEYS: [&str; 11] = [
    "direction",
    "stiffness",
    "damping",
    "lateral_stiffness",
    "lateral_damping",
    "start",
    "reach_time",
    "reach",
    "hold_time",
    "release_time",
    "retract",
];

fn hand_arg(d: &Bound<'_, PyDict>) -> PyResult<HandParams> {
    known_keys(d, "hand", &HAND_KEYS)?;
    let n = |k| number(d, "hand", k);
    Ok(HandParams {
        direction: vec2(&item(d, "hand", "direction")?, "hand.direction")?,
        stiffness: n("stiffness")?,
        damping: n("damping")?,
        lateral_stiffness: n("lateral_stiffness")?,
        lateral_damping: n("lateral_damping")?,
        start: n("start")?,
        reach_time: n("reach_time")?,
        reach: n("reach")?,
        hold_time: n("hold_time")?,
        release_time: n("release_time")?,
        retract: n("retract")?,
    })
}

fn sensor_arg(d: Option<&Bound<'_, PyDict>>) -> PyResult<SensorParams> {
    let mut p = SensorParams {
        bias: Vector::zeros(),
        noise_std: Vector::zeros(),
        seed: 0,
    };
    if let Some(d) = d {
        known_keys(d, "sensor", &["bias", "noise_std", "seed"])?;
        if let Some(b) = d.get_item("bias")? {
            p.bias = vec2(&b, "sensor.bias")?;
        }
        if let Some(s) = d.get_item("noise_std")? {
            p.noise_std = vec2(&s, "sensor.noise_std")?;
        }
        if let Some(s) = d.get_item("seed")? {
            p.seed = s
                .extract()
                .map_err(|_| ImpmapValueError::new_err("`sensor.seed` must be an integer >= 0"))?;
        }
    }
    Ok(p)
}

/// Columnar samples of a run, grown by `push`.
#[derive(Default)]
struct Columns {
    t: Vec<f64>,
    pairs: [Vec<f64>; 9],
    status: Vec<f64>,
}

impl Columns {
    fn with_capacity(n: usize) -> Self {
        Self {
            t: Vec::with_capacity(n),
            pairs: std::array::from_fn(|_| Vec::with_capacity(2 * n)),
            status: Vec::with_capacity(n),
        }
    }

    fn push(&mut self, s: &PlanarSample) {
        self.t.push(s.t);
        let v = [
            &s.force_raw,
            &s.force,
            &s.q_cmd,
            &s.qd_cmd,
            &s.qdd_cmd,
            &s.q,
            &s.x,
            &s.x_cmd,
            &s.x_twin,
        ];
        for (col, x) in self.pairs.iter_mut().zip(v) {
            col.extend_from_slice(x.as_slice());
        }
        self.status.push(f64::from(s.status.bits()));
    }

    /// A dict of numpy arrays, keyed by `COLUMNS`.
    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        let n = self.t.len();
        d.set_item(COLUMNS[0], owned_out(py, self.t, &[n])?)?;
        for (name, col) in COLUMNS[1..10].iter().zip(self.pairs) {
            d.set_item(*name, owned_out(py, col, &[n, 2])?)?;
        }
        d.set_item(COLUMNS[10], owned_out(py, self.status, &[n])?)?;
        Ok(d)
    }
}

/// The planar closed loop of the paper's experiment (the Rust `impmap_sim::planar::PlanarLoop`,
/// the loop `impmap experiment` runs): a simulated operator's hand pushes a 2R arm through a
/// noisy force sensor, the admittance controller commands the arm, and a CIC twin integrates
/// the ideal Cartesian response to the same processed force.
///
/// `ClosedLoop(robot, method, gains, equilibrium, *, hand, sensor=None, control_period=1e-3,
/// solver="ode3", substeps=1, keep_axes=None, cutoff_hz=None, max_velocity=None,
/// max_acceleration=None)` builds it on an ideal plant (the arm follows the command exactly):
///
/// - `robot`, `method` (`"smm"`, `"cct"`, `"ldmm"`, `"cic"`), `gains` (dimension 2),
///   `equilibrium` θ₀ (2,) [rad], `solver`, `substeps`, `keep_axes`, `cutoff_hz`,
///   `max_velocity`, `max_acceleration`: as for `Controller`;
/// - `hand`: a dict with the keys `direction` (2,) unit push direction, `stiffness` [N/m],
///   `damping` [N·s/m], `lateral_stiffness`, `lateral_damping`, `start` [s], `reach_time`
///   [s], `reach` [m], `hold_time` [s], `release_time` [s], `retract` [m];
/// - `sensor`: a dict with `bias` (2,) [N], `noise_std` (2,) [N], `seed` (int); zero noise
///   and bias when omitted.
///
/// `ClosedLoop.from_experiment(path, method)` builds the loop of one method of an
/// experiment file, plant included, exactly as `impmap experiment` does.
///
/// `step()` advances one control cycle and returns its sample as a dict of arrays; `run(n)`
/// advances `n` cycles and returns the columns (`t` (n,), `force_raw`, `force`, `q_cmd`,
/// `qd_cmd`, `qdd_cmd`, `q`, `x`, `x_cmd`, `x_twin` (n, 2), `status` (n,)); base frame, SI
/// units. A stopped plant or twin ends the loop: `failure` says when and why, and `run`
/// returns the cycles done before.
#[pyclass(module = "impmap", name = "ClosedLoop")]
pub(crate) struct PyClosedLoop {
    sim: PlanarLoop<'static, PlanarArm<2>>,
}

#[pymethods]
impl PyClosedLoop {
    /// The record's column names, in order.
    #[classattr]
    const COLUMNS: [&'static str; 11] = COLUMNS;

    #[new]
    #[pyo3(signature = (robot, method, gains, equilibrium, *, hand, sensor=None, control_period=1e-3, solver="ode3", substeps=1, keep_axes=None, cutoff_hz=None, max_velocity=None, max_acceleration=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: &Bound<'_, PyAny>,
        method: &Bound<'_, PyAny>,
        gains: &Bound<'_, PyAny>,
        equilibrium: &Bound<'_, PyAny>,
        hand: &Bound<'_, PyDict>,
        sensor: Option<&Bound<'_, PyDict>>,
        control_period: f64,
        solver: &str,
        substeps: usize,
        keep_axes: Option<[bool; 2]>,
        cutoff_hz: Option<f64>,
        max_velocity: Option<&Bound<'_, PyAny>>,
        max_acceleration: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let robot = robot_arg(robot)?.get();
        let RobotImpl::Planar(Planar::P2(arm)) = &robot.inner else {
            return Err(ImpmapValueError::new_err(format!(
                "the Python ClosedLoop drives a planar 2R arm (fum_scara() or PlanarArm([l1, l2])); got a robot with N = {} joints and a task of dimension {}",
                robot.inner.dof(),
                robot.inner.task_dim()
            )));
        };
        let mode: Mode = parse_mode(method)?;
        let g = gains_arg(gains)?.get();
        g.check_dim(2)?;
        let gains = g.validated::<2>()?;
        let q0 = vec2(equilibrium, "equilibrium")?;
        let mut cfg = ControllerConfig::new(*arm, mode, gains, q0);
        cfg.solver = parse_solver(solver)?;
        cfg.substeps = substeps;
        cfg.sensor = SensorConfig {
            cutoff_hz,
            keep_axes,
            ..SensorConfig::default()
        };
        cfg.limits = Limits {
            max_velocity: opt_vec2(max_velocity, "max_velocity")?,
            max_acceleration: opt_vec2(max_acceleration, "max_acceleration")?,
        };
        cfg.max_dt = cfg.max_dt.max(2.0 * control_period);
        let source = ForceSource::Operator {
            hand: Hand::new(hand_arg(hand)?),
            sensor: ForceSensor::new(sensor_arg(sensor)?),
        };
        let sim = PlanarLoop::new(PlanarLoopConfig {
            controller: cfg,
            control_period,
            plant: PlanarPlant::Ideal,
            source,
        })
        .map_err(core_err)?;
        Ok(Self { sim })
    }

    /// `ClosedLoop.from_experiment(path, method)`: the loop of `method` (`"smm"`, `"cct"`,
    /// `"ldmm"`) of the experiment file at `path`, with its operator, sensor, controller and
    /// plant, as `impmap experiment` runs it.
    #[staticmethod]
    fn from_experiment(path: &Bound<'_, PyAny>, method: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path: std::path::PathBuf = path
            .extract()
            .map_err(|_| shape_err("`path` must be a str or os.PathLike"))?;
        let exp = Experiment::load(Path::new(&path)).map_err(app_err)?;
        let mode = parse_mode(method)?;
        let source = ForceSource::Operator {
            hand: Hand::new(exp.hand),
            sensor: ForceSensor::new(exp.sensor),
        };
        let cfg = impmap_app::experiment::run::loop_config(&exp, mode, source).map_err(core_err)?;
        let sim = PlanarLoop::new(cfg).map_err(core_err)?;
        Ok(Self { sim })
    }

    /// `step()`: one control cycle; its sample as a dict of arrays (the keys of `COLUMNS`,
    /// each one row), or `None` when the loop has stopped (see `failure`).
    fn step<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        match self.sim.step() {
            Ok(s) => {
                let mut c = Columns::with_capacity(1);
                c.push(&s);
                Ok(Some(c.into_dict(py)?))
            }
            Err(_) => Ok(None),
        }
    }

    /// `run(n)`: up to `n` control cycles (fewer when the loop stops), with the GIL
    /// released; their samples as columns (see the class docs).
    fn run<'py>(&mut self, py: Python<'py>, n: usize) -> PyResult<Bound<'py, PyDict>> {
        let sim = &mut self.sim;
        let cols = py.detach(|| {
            let mut c = Columns::with_capacity(n);
            for _ in 0..n {
                match sim.step() {
                    Ok(s) => c.push(&s),
                    Err(_) => break,
                }
            }
            c
        });
        cols.into_dict(py)
    }

    /// Sample 0, the rest state at the equilibrium, as `step()` returns samples.
    fn initial_sample<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut c = Columns::with_capacity(1);
        c.push(&self.sim.initial_sample());
        c.into_dict(py)
    }

    /// Control cycles done.
    #[getter]
    fn cycles(&self) -> usize {
        self.sim.cycles()
    }

    /// Control period [s].
    #[getter]
    fn control_period(&self) -> f64 {
        self.sim.control_period()
    }

    /// Held control cycles so far.
    #[getter]
    fn held_cycles(&self) -> u64 {
        self.sim.events().held_cycles
    }

    /// Cycles whose command was velocity- or acceleration-limited so far.
    #[getter]
    fn limited_cycles(&self) -> u64 {
        self.sim.events().limited_cycles
    }

    /// Plant periods with a motor at its torque limit so far.
    #[getter]
    fn torque_saturated_periods(&self) -> u64 {
        self.sim.events().torque_saturated_periods
    }

    /// `None`, or `(time [s], reason)` of the cycle that stopped the loop.
    #[getter]
    fn failure(&self) -> Option<(f64, String)> {
        self.sim.failure().map(|f| (f.time, f.to_string()))
    }

    fn __repr__(&self) -> String {
        let mode = match self.sim.controller().mode() {
            Mode::Joint(m) => m.name(),
            Mode::Cic => "cic",
        };
        format!("ClosedLoop(method={mode:?}, cycles={})", self.sim.cycles())
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyClosedLoop>()?;
    Ok(())
}
