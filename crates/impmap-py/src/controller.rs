//! `Controller`: the core's allocation-free admittance controller (`impmap::control`), one
//! `update(wrench, dt)` per control cycle.

use crate::arrays::{array_in, load, state_arg, vec_out};
use crate::mapping::{gains_arg, parse_method};
use crate::robot::{robot_arg, Planar, RobotImpl};
use crate::{core_err, shape_err, ImpmapValueError};
use impmap::control::{Controller, ControllerConfig, Input, Limits, Mode, Output, SensorConfig, Status};
use impmap::integrate::Solver;
use impmap::robot::PlanarArm;
use impmap::{Matrix, Vector};
use pyo3::prelude::*;
use pyo3::types::PyString;

type Ctl = Controller<PlanarArm<2>, 2, 2, PlanarArm<2>>;

/// A controller mode from its name: `"smm"`, `"cct"`, `"ldmm"` or `"cic"` (any case).
pub(crate) fn parse_mode(method: &Bound<'_, PyAny>) -> PyResult<Mode> {
    Ok(
        match method
            .cast::<PyString>()
            .map(|s| s.to_string().to_ascii_lowercase())
        {
            Ok(s) if s == "cic" => Mode::Cic,
            _ => Mode::Joint(parse_method(method).map_err(|_| {
                ImpmapValueError::new_err(format!(
                    "`method` must be one of \"smm\", \"cct\", \"ldmm\", \"cic\"; got {}",
                    method
                ))
            })?),
        },
    )
}

/// A solver from its name (`"ode1"` … `"ode5"`, any case).
pub(crate) fn parse_solver(s: &str) -> PyResult<Solver> {
    Solver::ALL
        .into_iter()
        .find(|v| v.name() == s.to_ascii_lowercase())
        .ok_or_else(|| {
            ImpmapValueError::new_err(format!(
                "`solver` must be one of \"ode1\", \"ode2\", \"ode3\", \"ode4\", \"ode5\"; got {s:?}"
            ))
        })
}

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

/// One cycle's result; see `Controller.update`.
#[pyclass(module = "impmap", frozen, name = "ControllerOutput")]
pub(crate) struct PyControllerOutput {
    /// Joint position command `θ = θ₀ + θₑ` [rad], `(N,)`.
    #[pyo3(get)]
    q_cmd: Py<PyAny>,
    /// Joint velocity command θ̇ [rad/s] (feed-forward), `(N,)`.
    #[pyo3(get)]
    qd_cmd: Py<PyAny>,
    /// Joint acceleration command θ̈ [rad/s²] (feed-forward), `(N,)`.
    #[pyo3(get)]
    qdd_cmd: Py<PyAny>,
    /// Processed force that drove the cycle [N], base frame, `(M,)`.
    #[pyo3(get)]
    force: Py<PyAny>,
    /// Task position of the command `X(q_cmd)` [m], base frame, `(M,)`.
    #[pyo3(get)]
    x_cmd: Py<PyAny>,
    /// Singularity measure at `q_cmd` (`|sin θ₂|` for the 2R arm).
    #[pyo3(get)]
    singularity_measure: f64,
    /// Previous `q_cmd` minus this cycle's `q_measured` [rad], `(N,)`, or `None`.
    #[pyo3(get)]
    tracking_error: Py<PyAny>,
    /// The status bits (bit i = the i-th name of `Controller.STATUS_FLAGS`).
    #[pyo3(get)]
    status: u16,
    /// The names of the set status flags, e.g. `("held_wrench_non_finite",)`; empty when nominal.
    #[pyo3(get)]
    flags: Vec<&'static str>,
    /// `True` when the cycle held the last safe command (any `held_*` flag).
    #[pyo3(get)]
    held: bool,
}

#[pymethods]
impl PyControllerOutput {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "ControllerOutput(q_cmd={}, flags={:?})",
            self.q_cmd.bind(py),
            self.flags
        )
    }
}

/// The real-time admittance controller of the paper's experiment (the core's
/// `impmap::control::Controller`): measured wrench in, joint position command out.
///
/// `Controller(robot, method, gains, equilibrium, *, solver="ode3", substeps=1, cutoff_hz=None,
/// keep_axes=None, bias=None, dead_band=None, max_force=None, sensor_rotation=None,
/// max_velocity=None, max_acceleration=None, singularity_threshold=None,
/// singularity_warning=None, gain_time_constant=None, max_dt=None)`
///
/// - `robot`: a planar 2R arm (`fum_scara()` or `PlanarArm([l1, l2])`);
/// - `method`: `"smm"`, `"cct"`, `"ldmm"` (the joint law of that mapping) or `"cic"`
///   (Cartesian impedance followed by exact inverse kinematics);
/// - `gains`: `CartesianGains` of dimension 2 [kg, N·s/m, N/m];
/// - `equilibrium`: θ₀ (2,) [rad]; the command starts there, at rest;
/// - sensor processing: `bias` (2,) [N] subtracted, `sensor_rotation` (2, 2) base-from-sensor,
///   `cutoff_hz` low-pass [Hz], `dead_band` (2,) [N], `keep_axes` (2,) bools (the paper keeps
///   only the push axis), `max_force` [N] (larger readings are held);
/// - limits: `max_velocity` (2,) [rad/s], `max_acceleration` (2,) [rad/s²];
/// - `singularity_threshold` / `singularity_warning` (dimensionless), `gain_time_constant`
///   [s] of `set_gains`' blend, `max_dt` [s] the longest accepted cycle.
///
/// Each `update` allocates nothing in the core; from Python it costs about a microsecond, so
/// a 1 kHz loop written in Python can drive it.
#[pyclass(module = "impmap", name = "Controller")]
pub(crate) struct PyController {
    ctl: Ctl,
    out: Output<2, 2>,
}

#[pymethods]
impl PyController {
    /// The status flag names, bit 0 first.
    #[classattr]
    const STATUS_FLAGS: [&'static str; 11] = [
        "held_wrench_non_finite",
        "held_wrench_over_limit",
        "held_q_measured_non_finite",
        "held_dt_invalid",
        "held_singular",
        "held_unreachable",
        "held_numerical",
        "singularity_warning",
        "velocity_limited",
        "acceleration_limited",
        "blending_gains",
    ];

    #[new]
    #[pyo3(signature = (robot, method, gains, equilibrium, *, solver="ode3", substeps=1, cutoff_hz=None, keep_axes=None, bias=None, dead_band=None, max_force=None, sensor_rotation=None, max_velocity=None, max_acceleration=None, singularity_threshold=None, singularity_warning=None, gain_time_constant=None, max_dt=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: &Bound<'_, PyAny>,
        method: &Bound<'_, PyAny>,
        gains: &Bound<'_, PyAny>,
        equilibrium: &Bound<'_, PyAny>,
        solver: &str,
        substeps: usize,
        cutoff_hz: Option<f64>,
        keep_axes: Option<[bool; 2]>,
        bias: Option<&Bound<'_, PyAny>>,
        dead_band: Option<&Bound<'_, PyAny>>,
        max_force: Option<f64>,
        sensor_rotation: Option<&Bound<'_, PyAny>>,
        max_velocity: Option<&Bound<'_, PyAny>>,
        max_acceleration: Option<&Bound<'_, PyAny>>,
        singularity_threshold: Option<f64>,
        singularity_warning: Option<f64>,
        gain_time_constant: Option<f64>,
        max_dt: Option<f64>,
    ) -> PyResult<Self> {
        let robot = robot_arg(robot)?.get();
        let RobotImpl::Planar(Planar::P2(arm)) = &robot.inner else {
            return Err(ImpmapValueError::new_err(format!(
                "the Python Controller drives a planar 2R arm (fum_scara() or PlanarArm([l1, l2])); got a robot with N = {} joints and a task of dimension {}",
                robot.inner.dof(),
                robot.inner.task_dim()
            )));
        };
        let mode = parse_mode(method)?;
        let g = gains_arg(gains)?.get();
        g.check_dim(2)?;
        let gains = g.validated::<2>()?;
        let q0 = vec2(equilibrium, "equilibrium")?;
        let mut cfg = ControllerConfig::new(*arm, mode, gains, q0);
        cfg.solver = parse_solver(solver)?;
        cfg.substeps = substeps;
        let rotation = match sensor_rotation.filter(|o| !o.is_none()) {
            Some(r) => Some(crate::arrays::matrix_arg::<2, 2>(r, "sensor_rotation")?),
            None => None,
        };
        cfg.sensor = SensorConfig {
            bias: opt_vec2(bias, "bias")?,
            rotation: rotation.map(|r: Matrix<2, 2>| r),
            cutoff_hz,
            dead_band: opt_vec2(dead_band, "dead_band")?,
            keep_axes,
            max_force,
            ..SensorConfig::default()
        };
        cfg.limits = Limits {
            max_velocity: opt_vec2(max_velocity, "max_velocity")?,
            max_acceleration: opt_vec2(max_acceleration, "max_acceleration")?,
        };
        if let Some(v) = singularity_threshold {
            cfg.singularity_threshold = v;
        }
        if let Some(v) = singularity_warning {
            cfg.singularity_warning = v;
        }
        if let Some(v) = gain_time_constant {
            cfg.gain_time_constant = v;
        }
        if let Some(v) = max_dt {
            cfg.max_dt = v;
        }
        let ctl = Controller::with_inverse_kinematics(cfg, *arm).map_err(core_err)?;
        let out = ctl.rest_output();
        Ok(Self { ctl, out })
    }

    /// `update(wrench, dt, q_measured=None)`: one control cycle. `wrench` (2,) [N] is the raw
    /// sensor reading (sensor frame), `dt` [s] the time since the previous cycle, `q_measured`
    /// (2,) [rad] the measured joints (monitoring only). A NaN wrench or a bad `dt` is not an
    /// exception: the cycle holds the last safe command and says so in the flags. Returns a
    /// `ControllerOutput` (`q_cmd`, `qd_cmd`, `qdd_cmd`, `flags`, `held`, …).
    #[pyo3(signature = (wrench, dt, q_measured=None))]
    fn update(
        &mut self,
        py: Python<'_>,
        wrench: &Bound<'_, PyAny>,
        dt: f64,
        q_measured: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyControllerOutput> {
        // The wrench may be NaN (the controller holds on it), so its finiteness is not checked.
        let w = array_in(wrench, "wrench", "(2,)")?;
        let wv = w.view();
        if wv.shape() != [2] {
            return Err(shape_err(format!(
                "`wrench` must have shape (2,); got shape {}",
                crate::arrays::shape_str(wv.shape())
            )));
        }
        let mut input = Input::new(Vector::<2>::new(wv[[0]], wv[[1]]), dt);
        if let Some(qm) = q_measured.filter(|o| !o.is_none()) {
            let a = array_in(qm, "q_measured", "(2,)")?;
            let v = a.view();
            if v.shape() != [2] {
                return Err(shape_err(format!(
                    "`q_measured` must have shape (2,); got shape {}",
                    crate::arrays::shape_str(v.shape())
                )));
            }
            input.q_measured = Some(Vector::<2>::new(v[[0]], v[[1]]));
        }
        let status = self.ctl.update(&input, &mut self.out);
        Ok(output_of(py, &self.out, status))
    }

    /// `set_gains(gains)`: blends to new `CartesianGains` (dimension 2) with the configured
    /// time constant.
    fn set_gains(&mut self, gains: &Bound<'_, PyAny>) -> PyResult<()> {
        let g = gains_arg(gains)?.get();
        g.check_dim(2)?;
        self.ctl.set_gains(g.validated::<2>()?);
        Ok(())
    }

    /// `reset()`: back to the equilibrium, at rest, clock at zero, filter and blend settled.
    fn reset(&mut self) {
        self.ctl.reset();
        self.out = self.ctl.rest_output();
    }

    /// `tare()`: takes the last raw reading as the sensor bias; returns it (2,) [N], or `None`
    /// before the first reading.
    fn tare<'py>(&mut self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArrayDyn<f64>>> {
        self.ctl.tare().map(|b| vec_out(py, b.as_slice()))
    }

    /// Controller time [s]: the sum of the accepted cycle times.
    #[getter]
    fn time(&self) -> f64 {
        self.ctl.time()
    }

    /// The output at rest (the equilibrium command), as before the first cycle.
    fn rest_output(&self, py: Python<'_>) -> PyControllerOutput {
        output_of(py, &self.ctl.rest_output(), Status::OK)
    }

    /// Equilibrium θ₀ [rad], `(2,)`.
    #[getter]
    fn equilibrium<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArrayDyn<f64>> {
        vec_out(py, self.ctl.equilibrium().as_slice())
    }

    /// Equilibrium task position X₀ = X(θ₀) [m], `(2,)`.
    #[getter]
    fn equilibrium_task<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArrayDyn<f64>> {
        vec_out(py, self.ctl.equilibrium_task().as_slice())
    }

    fn __repr__(&self) -> String {
        let mode = match self.ctl.mode() {
            Mode::Joint(m) => m.name(),
            Mode::Cic => "cic",
        };
        format!("Controller(method={mode:?}, time={})", self.ctl.time())
    }
}

fn output_of(py: Python<'_>, o: &Output<2, 2>, status: Status) -> PyControllerOutput {
    PyControllerOutput {
        q_cmd: vec_out(py, o.q_cmd.as_slice()).into_any().unbind(),
        qd_cmd: vec_out(py, o.qd_cmd.as_slice()).into_any().unbind(),
        qdd_cmd: vec_out(py, o.qdd_cmd.as_slice()).into_any().unbind(),
        force: vec_out(py, o.force.as_slice()).into_any().unbind(),
        x_cmd: vec_out(py, o.x_cmd.as_slice()).into_any().unbind(),
        singularity_measure: o.singularity_measure,
        tracking_error: o
            .tracking_error
            .map_or_else(|| py.None(), |e| vec_out(py, e.as_slice()).into_any().unbind()),
        status: status.bits(),
        flags: status.names().collect(),
        held: status.is_held(),
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyController>()?;
    m.add_class::<PyControllerOutput>()?;
    Ok(())
}
