//! The controller's configuration: the `[controller]` (with `[controller.sensor]`,
//! `[controller.limits]` and `[controller.tracking]`), `[gains]`, `[nullspace]` and
//! `[equilibrium]` tables of an experiment file, read from a TOML string into the core's
//! validated [`ControllerConfig`].
//!
//! The keys are those of `scenarios/panda-experiment.toml` (documented there key by key), so a
//! whole experiment file may be passed: its other tables (`[robot]`, `[plant]`, …) describe the
//! simulated experiment and are ignored here. Inside the four tables unknown keys are errors.
//! `[controller]` takes five keys of its own besides:
//!
//! - `max_dt` [s]: the longest accepted cycle (default 0.05; longer cycles are held);
//! - `gain_time_constant` [s]: the blend of `impmap_controller_set_gains` (default 0.1);
//! - `reset_tolerance` [rad or m]: how far the measured joints may be from `θ₀` at
//!   `impmap_controller_reset` (default 0.05);
//! - `[controller.tracking]` `stiffness`, `damping`: the joint gains `K_p` [N·m/rad] and `K_d`
//!   [N·m·s/rad] of the tracking torque (a number for every joint or one per joint, each
//!   `≥ 0`), and `gravity` [m/s², base axes] (default `[0, 0, -9.81]`).
//!
//! Every refusal names the dotted key and the 1-based line of the TOML text.

// `!(x > t)` is deliberate: it is true for NaN, which must count as failing.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::impmap_status::{
    IMPMAP_DIMENSION, IMPMAP_GAIN, IMPMAP_NON_FINITE, IMPMAP_OUT_OF_RANGE, IMPMAP_PARSE, IMPMAP_SINGULAR,
};
use crate::model::Task;
use crate::{impmap_status, Failure};
use impmap::control::wrench::{SensorMount, Tool};
use impmap::control::{
    damping_from_ratio, ControllerConfig, Limits, Mode, SensorConfig, DEFAULT_GAIN_TIME_CONSTANT,
    DEFAULT_MAX_DT, DEFAULT_SINGULARITY_WARNING,
};
use impmap::integrate::Solver;
use impmap::law::nullspace::NullSpaceGains;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::robot::{so3, JointKind, GRAVITY};
use impmap::{CartesianGains, CartesianImpedance, Matrix, Vector};
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

/// Default of `controller.reset_tolerance` [rad or m].
pub const IMPMAP_DEFAULT_RESET_TOLERANCE: f64 = 0.05;

type SList = Spanned<Vec<Spanned<f64>>>;
type SValue = Spanned<toml::Value>;

/// The four tables; an experiment file's other tables are not this reader's.
#[derive(Debug, Deserialize)]
pub(crate) struct RawFile {
    controller: Option<Spanned<RawController>>,
    gains: Option<Spanned<RawGains>>,
    nullspace: Option<Spanned<RawNullSpace>>,
    equilibrium: Option<Spanned<RawEquilibrium>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    methods: Option<Spanned<Vec<Spanned<String>>>>,
    solver: Option<Spanned<String>>,
    substeps: Option<Spanned<i64>>,
    singularity_threshold: Option<Spanned<f64>>,
    singularity_warning: Option<Spanned<f64>>,
    max_dt: Option<Spanned<f64>>,
    gain_time_constant: Option<Spanned<f64>>,
    reset_tolerance: Option<Spanned<f64>>,
    sensor: Option<RawSensor>,
    limits: Option<RawLimits>,
    tracking: Option<Spanned<RawTracking>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSensor {
    mount_rpy_deg: Option<SList>,
    mount_offset: Option<SList>,
    tool_mass: Option<Spanned<f64>>,
    tool_com: Option<SList>,
    bias: Option<SList>,
    cutoff_hz: Option<Spanned<f64>>,
    dead_band: Option<SList>,
    keep_axes: Option<Spanned<Vec<Spanned<bool>>>>,
    max_force: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    max_velocity: Option<SList>,
    max_acceleration: Option<SList>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTracking {
    stiffness: SValue,
    damping: SValue,
    gravity: Option<SList>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGains {
    mass: SValue,
    damping: Option<SValue>,
    damping_ratio: Option<Spanned<f64>>,
    stiffness: SValue,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNullSpace {
    mass: SValue,
    damping: SValue,
    stiffness: SValue,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEquilibrium {
    unit: Option<Spanned<String>>,
    joints: SList,
}

/// Where a message points: the TOML text, for line numbers.
#[derive(Clone, Copy)]
pub(crate) struct Locator<'a> {
    src: &'a str,
}

impl Locator<'_> {
    fn line(&self, span: &Range<usize>) -> usize {
        let end = span.start.min(self.src.len());
        self.src.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count() + 1
    }
    fn err(
        &self,
        status: impmap_status,
        span: &Range<usize>,
        key: &str,
        reason: impl std::fmt::Display,
    ) -> Failure {
        Failure::new(
            status,
            format!(
                "controller configuration, line {}: `{key}`: {reason}",
                self.line(span)
            ),
        )
    }
    fn missing(&self, table: &str, reason: impl std::fmt::Display) -> Failure {
        Failure::new(
            IMPMAP_PARSE,
            format!("controller configuration: `[{table}]`: {reason}"),
        )
    }
}

/// Reads the tables out of `src`.
///
/// # Errors
/// `IMPMAP_PARSE` for malformed TOML, a value of the wrong type or an unknown key, naming its
/// line.
pub(crate) fn parse(src: &str) -> Result<RawFile, Failure> {
    toml::from_str::<RawFile>(src).map_err(|e| {
        let line = e.span().map(|s| Locator { src }.line(&s));
        Failure::new(
            IMPMAP_PARSE,
            format!(
                "controller configuration{}: {}",
                line.map_or_else(String::new, |l| format!(", line {l}")),
                e.message()
            ),
        )
    })
}

/// What a controller's robot tells the reader: joint kinds and position limits.
pub(crate) struct Joints<'a> {
    pub names: &'a [String],
    pub kinds: &'a [JointKind],
    pub limits: &'a [(f64, f64)],
}

/// The tracking torque's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracking<const N: usize> {
    /// `K_p` per joint [N·m/rad or N/m].
    pub kp: Vector<N>,
    /// `K_d` per joint [N·m·s/rad or N·s/m].
    pub kd: Vector<N>,
    /// Gravity in base axes [m/s²].
    pub gravity: Vector<3>,
}

/// Everything the controller handle needs beyond the core's configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extras<const N: usize> {
    /// The tracking torque, when configured.
    pub tracking: Option<Tracking<N>>,
    /// `controller.reset_tolerance` [rad or m].
    pub reset_tolerance: f64,
}

fn num(x: &toml::Value) -> Option<f64> {
    match x {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) => Some(*f),
        _ => None,
    }
}

/// A `d×d` matrix (row-major entries) given as a diagonal, a full matrix (rows), or, with
/// `scalar`, one number times the identity.
fn square(loc: &Locator, v: &SValue, key: &str, d: usize, scalar: bool) -> Result<Vec<f64>, Failure> {
    let shape = format!(
        "expected {}a diagonal of {d} numbers or a full {d}×{d} matrix of numbers (rows)",
        if scalar {
            "one number (times the identity), "
        } else {
            ""
        }
    );
    let bad = |why: &str| loc.err(IMPMAP_PARSE, &v.span(), key, format!("{why}; {shape}"));
    let mut out = vec![0.0; d * d];
    match v.get_ref() {
        x if scalar && num(x).is_some() => {
            let a = num(x).unwrap_or(f64::NAN);
            for i in 0..d {
                out[i * d + i] = a;
            }
        }
        toml::Value::Array(items) if items.len() == d && items.iter().all(|x| num(x).is_some()) => {
            for (i, x) in items.iter().enumerate() {
                out[i * d + i] = num(x).unwrap_or(f64::NAN);
            }
        }
        toml::Value::Array(rows)
            if rows.len() == d && rows.iter().all(|r| matches!(r, toml::Value::Array(_))) =>
        {
            for (i, r) in rows.iter().enumerate() {
                let toml::Value::Array(r) = r else {
                    return Err(bad("not a matrix"));
                };
                if r.len() != d {
                    return Err(bad(&format!("row {i} has {} entries", r.len())));
                }
                for (j, x) in r.iter().enumerate() {
                    out[i * d + j] =
                        num(x).ok_or_else(|| bad(&format!("entry [{i}][{j}] is not a number")))?;
                }
            }
        }
        toml::Value::Array(items) => return Err(bad(&format!("has {} entries", items.len()))),
        _ => return Err(bad("not a number or an array")),
    }
    if let Some(i) = out.iter().position(|x| !x.is_finite()) {
        return Err(loc.err(
            IMPMAP_NON_FINITE,
            &v.span(),
            key,
            format!("entry {i} is not finite"),
        ));
    }
    Ok(out)
}

/// `n` finite numbers at `key`, each passing `ok` (described by `what`).
fn list(
    loc: &Locator,
    v: &SList,
    key: &str,
    n: usize,
    what: &str,
    ok: fn(f64) -> bool,
) -> Result<Vec<f64>, Failure> {
    let items = v.get_ref();
    if items.len() != n {
        return Err(loc.err(
            IMPMAP_DIMENSION,
            &v.span(),
            key,
            format!("has {} entries; expected {n} ({what})", items.len()),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let a = *x.get_ref();
            if !a.is_finite() {
                Err(loc.err(
                    IMPMAP_NON_FINITE,
                    &x.span(),
                    &format!("{key}[{i}]"),
                    format!("{a} is not finite"),
                ))
            } else if !ok(a) {
                Err(loc.err(
                    IMPMAP_OUT_OF_RANGE,
                    &x.span(),
                    &format!("{key}[{i}]"),
                    format!("{a} is not {what}"),
                ))
            } else {
                Ok(a)
            }
        })
        .collect()
}

/// A number or one per joint, each `≥ 0` and finite.
fn per_joint(loc: &Locator, v: &SValue, key: &str, n: usize, what: &str) -> Result<Vec<f64>, Failure> {
    let vals: Vec<f64> = match v.get_ref() {
        x if num(x).is_some() => vec![num(x).unwrap_or(f64::NAN); n],
        toml::Value::Array(items) if items.len() == n => items
            .iter()
            .map(|x| {
                num(x).ok_or_else(|| {
                    loc.err(IMPMAP_PARSE, &v.span(), key, format!("expected numbers ({what})"))
                })
            })
            .collect::<Result<_, _>>()?,
        toml::Value::Array(items) => {
            return Err(loc.err(
                IMPMAP_DIMENSION,
                &v.span(),
                key,
                format!("has {} entries; expected one number or {n} ({what})", items.len()),
            ))
        }
        _ => {
            return Err(loc.err(
                IMPMAP_PARSE,
                &v.span(),
                key,
                format!("expected a number or {n} numbers ({what})"),
            ))
        }
    };
    if let Some((i, a)) = vals
        .iter()
        .enumerate()
        .find(|(_, a)| !(a.is_finite() && **a >= 0.0))
    {
        return Err(loc.err(
            IMPMAP_OUT_OF_RANGE,
            &v.span(),
            &format!("{key}[{i}]"),
            format!("{a} is not {what}"),
        ));
    }
    Ok(vals)
}

fn finite_at(
    loc: &Locator,
    v: &Spanned<f64>,
    key: &str,
    what: &str,
    ok: fn(f64) -> bool,
) -> Result<f64, Failure> {
    let a = *v.get_ref();
    if !a.is_finite() {
        return Err(loc.err(
            IMPMAP_NON_FINITE,
            &v.span(),
            key,
            format!("{a} is not finite; expected {what}"),
        ));
    }
    if !ok(a) {
        return Err(loc.err(IMPMAP_OUT_OF_RANGE, &v.span(), key, format!("{a} is not {what}")));
    }
    Ok(a)
}

/// The file's key of a core configuration field, and the span to point at.
fn key_of(field: &str) -> String {
    let renames = [
        ("sensor.mount.rotation", "controller.sensor.mount_rpy_deg"),
        ("sensor.mount.offset", "controller.sensor.mount_offset"),
        ("sensor.mount", "controller.sensor.mount_rpy_deg"),
        ("sensor.tool.mass", "controller.sensor.tool_mass"),
        ("sensor.tool.com", "controller.sensor.tool_com"),
        ("sensor.tool", "controller.sensor.tool_mass"),
        ("equilibrium", "equilibrium.joints"),
        ("nullspace", "nullspace"),
        ("mass", "gains.mass"),
        ("damping", "gains.damping"),
        ("stiffness", "gains.stiffness"),
    ];
    for (from, to) in renames {
        if let Some(rest) = field.strip_prefix(from) {
            if rest.is_empty() || rest.starts_with('[') || rest.starts_with('.') {
                return format!("{to}{rest}");
            }
        }
    }
    if field.starts_with("nullspace.") {
        return field.to_owned();
    }
    format!("controller.{field}")
}

/// The reader's view of the whole text, with the span of every key it read.
pub(crate) struct Reader<'a> {
    loc: Locator<'a>,
    raw: &'a RawFile,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(src: &'a str, raw: &'a RawFile) -> Self {
        Self {
            loc: Locator { src },
            raw,
        }
    }

    fn controller(&self) -> Option<&RawController> {
        self.raw.controller.as_ref().map(Spanned::get_ref)
    }

    /// The span that best locates `key` (the value if it was read, else its table).
    fn span_of(&self, key: &str) -> Range<usize> {
        let c = self.controller();
        let s = c.and_then(|c| c.sensor.as_ref());
        let l = c.and_then(|c| c.limits.as_ref());
        let leaf = key.split('[').next().unwrap_or(key);
        let found = match leaf {
            "controller.sensor.mount_rpy_deg" => s.and_then(|s| s.mount_rpy_deg.as_ref()).map(Spanned::span),
            "controller.sensor.mount_offset" => s.and_then(|s| s.mount_offset.as_ref()).map(Spanned::span),
            "controller.sensor.tool_mass" => s.and_then(|s| s.tool_mass.as_ref()).map(Spanned::span),
            "controller.sensor.tool_com" => s.and_then(|s| s.tool_com.as_ref()).map(Spanned::span),
            "controller.sensor.bias" => s.and_then(|s| s.bias.as_ref()).map(Spanned::span),
            "controller.sensor.cutoff_hz" => s.and_then(|s| s.cutoff_hz.as_ref()).map(Spanned::span),
            "controller.sensor.dead_band" => s.and_then(|s| s.dead_band.as_ref()).map(Spanned::span),
            "controller.sensor.keep_axes" => s.and_then(|s| s.keep_axes.as_ref()).map(Spanned::span),
            "controller.sensor.max_force" => s.and_then(|s| s.max_force.as_ref()).map(Spanned::span),
            "controller.limits.max_velocity" => l.and_then(|l| l.max_velocity.as_ref()).map(Spanned::span),
            "controller.limits.max_acceleration" => {
                l.and_then(|l| l.max_acceleration.as_ref()).map(Spanned::span)
            }
            "controller.singularity_threshold" => c
                .and_then(|c| c.singularity_threshold.as_ref())
                .map(Spanned::span),
            "controller.singularity_warning" => {
                c.and_then(|c| c.singularity_warning.as_ref()).map(Spanned::span)
            }
            "controller.substeps" => c.and_then(|c| c.substeps.as_ref()).map(Spanned::span),
            "controller.max_dt" => c.and_then(|c| c.max_dt.as_ref()).map(Spanned::span),
            "controller.gain_time_constant" => {
                c.and_then(|c| c.gain_time_constant.as_ref()).map(Spanned::span)
            }
            "gains.mass" => self.raw.gains.as_ref().map(|g| g.get_ref().mass.span()),
            "gains.stiffness" => self.raw.gains.as_ref().map(|g| g.get_ref().stiffness.span()),
            "gains.damping" => self.raw.gains.as_ref().map(|g| {
                let g = g.get_ref();
                g.damping
                    .as_ref()
                    .map(Spanned::span)
                    .or_else(|| g.damping_ratio.as_ref().map(Spanned::span))
                    .unwrap_or_else(|| g.mass.span())
            }),
            "equilibrium.joints" => self.raw.equilibrium.as_ref().map(|e| e.get_ref().joints.span()),
            k if k.starts_with("nullspace") => self.raw.nullspace.as_ref().map(|n| {
                let n = n.get_ref();
                match k {
                    "nullspace.damping" => n.damping.span(),
                    "nullspace.stiffness" => n.stiffness.span(),
                    _ => n.mass.span(),
                }
            }),
            _ => None,
        };
        found
            .or_else(|| self.raw.controller.as_ref().map(Spanned::span))
            .unwrap_or(0..0)
    }

    /// A core validation error, at the file's key.
    fn core(&self, e: &impmap::Error) -> Failure {
        let status = crate::status_of(e);
        match e.field() {
            Some(f) => {
                let key = key_of(&f.to_string());
                let reason = match e {
                    impmap::Error::InvalidParameter { reason, .. } => reason.clone(),
                    impmap::Error::InvalidGain { problem, .. } => format!("the matrix {problem}"),
                    other => other.to_string(),
                };
                self.loc.err(status, &self.span_of(&key), &key, reason)
            }
            None => self.loc.err(
                status,
                &self.span_of("equilibrium.joints"),
                "equilibrium.joints",
                e,
            ),
        }
    }

    /// The method, checked against `controller.methods` when the file lists some.
    pub(crate) fn method(&self, method: Method) -> Result<(), Failure> {
        if let Some(ms) = self.controller().and_then(|c| c.methods.as_ref()) {
            let names: Vec<&str> = ms.get_ref().iter().map(|m| m.get_ref().as_str()).collect();
            for m in ms.get_ref() {
                if !["smm", "cct", "ldmm", "cic"].contains(&m.get_ref().as_str()) {
                    return Err(self.loc.err(
                        IMPMAP_PARSE,
                        &m.span(),
                        "controller.methods",
                        format!(
                            "unknown method `{}`; valid methods: \"smm\", \"cct\", \"ldmm\"",
                            m.get_ref()
                        ),
                    ));
                }
            }
            if !names.contains(&method.name()) {
                return Err(self.loc.err(
                    IMPMAP_OUT_OF_RANGE,
                    &ms.span(),
                    "controller.methods",
                    format!(
                        "lists {names:?}, which does not include the requested method \"{}\"",
                        method.name()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The equilibrium `θ₀` in SI units (revolute joints in `unit`, prismatic in metres),
    /// inside the joints' position limits.
    pub(crate) fn equilibrium(&self, j: &Joints) -> Result<Vec<f64>, Failure> {
        let e = self
            .raw
            .equilibrium
            .as_ref()
            .ok_or_else(|| {
                self.loc.missing(
                    "equilibrium",
                    "is missing; give `joints = [...]` (one per moving joint) and `unit`",
                )
            })?
            .get_ref();
        let scale = match e.unit.as_ref().map(|u| (u.get_ref().as_str(), u.span())) {
            None | Some(("rad", _)) => 1.0,
            Some(("deg", _)) => std::f64::consts::PI / 180.0,
            Some((other, span)) => {
                return Err(self.loc.err(
                    IMPMAP_PARSE,
                    &span,
                    "equilibrium.unit",
                    format!("unknown unit `{other}`; valid units: \"deg\", \"rad\" (prismatic joints are always in metres)"),
                ))
            }
        };
        let n = j.names.len();
        let vals = list(
            &self.loc,
            &e.joints,
            "equilibrium.joints",
            n,
            "joint positions, one per moving joint",
            |_| true,
        )?;
        let mut q = Vec::with_capacity(n);
        for (i, v) in vals.iter().enumerate() {
            let si = if j.kinds[i] == JointKind::Revolute {
                v * scale
            } else {
                *v
            };
            let (lo, hi) = j.limits[i];
            if !(si >= lo - 1e-12 && si <= hi + 1e-12) {
                return Err(self.loc.err(
                    IMPMAP_OUT_OF_RANGE,
                    &e.joints.get_ref()[i].span(),
                    &format!("equilibrium.joints[{i}]"),
                    format!(
                        "joint `{}` at {si:.6} is outside its URDF limits [{lo:.6}, {hi:.6}]",
                        j.names[i]
                    ),
                ));
            }
            q.push(si);
        }
        Ok(q)
    }

    /// The Cartesian gains of an `M`-dimensional task.
    pub(crate) fn gains<const M: usize>(&self) -> Result<CartesianGains<M>, Failure> {
        let g = self
            .raw
            .gains
            .as_ref()
            .ok_or_else(|| {
                self.loc.missing(
                    "gains",
                    "is missing; give mass, stiffness and damping (or damping_ratio)",
                )
            })?
            .get_ref();
        let m = |v: &SValue, key: &str| {
            square(&self.loc, v, key, M, false).map(|e| Matrix::<M, M>::from_row_slice(&e))
        };
        let mass = m(&g.mass, "gains.mass")?;
        let stiffness = m(&g.stiffness, "gains.stiffness")?;
        let damping = match (&g.damping, &g.damping_ratio) {
            (Some(d), None) => m(d, "gains.damping")?,
            (None, Some(z)) => {
                let zeta = finite_at(&self.loc, z, "gains.damping_ratio", "a damping ratio ζ >= 0", |z| z >= 0.0)?;
                damping_from_ratio(&mass, &stiffness, zeta).map_err(|e| self.core(&e))?
            }
            (Some(d), Some(_)) => {
                return Err(self.loc.err(
                    IMPMAP_PARSE,
                    &d.span(),
                    "gains.damping",
                    "give either damping (a matrix) or damping_ratio (ζ, designed from mass and stiffness), not both",
                ))
            }
            (None, None) => {
                return Err(self.loc.missing(
                    "gains",
                    "needs damping (a matrix [N·s/m; N·m·s/rad]) or damping_ratio (ζ, e.g. 1 for critical damping)",
                ))
            }
        };
        CartesianGains::new(CartesianImpedance {
            mass,
            damping,
            stiffness,
        })
        .map_err(|e| self.core(&e))
    }

    /// The whole configuration of a controller of `robot` (`N` joints, an `M`-dimensional
    /// task) in `mode`.
    pub(crate) fn config<R, const N: usize, const M: usize>(
        &self,
        robot: R,
        task: Task,
        method: Method,
        joints: &Joints,
    ) -> Result<(ControllerConfig<R, N, M>, Extras<N>), Failure> {
        self.method(method)?;
        let loc = &self.loc;
        let q0 = Vector::<N>::from_column_slice(&self.equilibrium(joints)?);
        let gains = self.gains::<M>()?;
        let mut cfg = ControllerConfig::new(robot, Mode::Joint(method), gains, q0);
        let c = self.controller();
        let threshold = match c.and_then(|c| c.singularity_threshold.as_ref()) {
            None => DEFAULT_SINGULARITY_THRESHOLD,
            Some(v) => finite_at(
                loc,
                v,
                "controller.singularity_threshold",
                "a number in [0, 1)",
                |t| (0.0..1.0).contains(&t),
            )?,
        };
        cfg.singularity_threshold = threshold;
        cfg.singularity_warning = match c.and_then(|c| c.singularity_warning.as_ref()) {
            None => DEFAULT_SINGULARITY_WARNING.max(threshold * 2.0),
            Some(v) => {
                let w = finite_at(
                    loc,
                    v,
                    "controller.singularity_warning",
                    "a number above singularity_threshold",
                    |_| true,
                )?;
                if !(w > threshold) {
                    return Err(loc.err(
                        IMPMAP_OUT_OF_RANGE,
                        &v.span(),
                        "controller.singularity_warning",
                        format!("{w} is not above the stop threshold {threshold}"),
                    ));
                }
                w
            }
        };
        if let Some(s) = c.and_then(|c| c.solver.as_ref()) {
            cfg.solver = Solver::ALL
                .into_iter()
                .find(|v| v.name() == s.get_ref().as_str())
                .ok_or_else(|| {
                    loc.err(
                        IMPMAP_PARSE,
                        &s.span(),
                        "controller.solver",
                        format!(
                            "unknown solver `{}`; valid solvers: \"ode1\" … \"ode5\"",
                            s.get_ref()
                        ),
                    )
                })?;
        }
        if let Some(s) = c.and_then(|c| c.substeps.as_ref()) {
            let v = *s.get_ref();
            cfg.substeps = usize::try_from(v).map_err(|_| {
                loc.err(
                    IMPMAP_OUT_OF_RANGE,
                    &s.span(),
                    "controller.substeps",
                    format!("{v} is not a count >= 1"),
                )
            })?;
        }
        cfg.max_dt = match c.and_then(|c| c.max_dt.as_ref()) {
            None => DEFAULT_MAX_DT,
            Some(v) => finite_at(loc, v, "controller.max_dt", "a time > 0 [s]", |t| t > 0.0)?,
        };
        cfg.gain_time_constant = match c.and_then(|c| c.gain_time_constant.as_ref()) {
            None => DEFAULT_GAIN_TIME_CONSTANT,
            Some(v) => finite_at(loc, v, "controller.gain_time_constant", "a time >= 0 [s]", |t| {
                t >= 0.0
            })?,
        };
        let reset_tolerance = match c.and_then(|c| c.reset_tolerance.as_ref()) {
            None => IMPMAP_DEFAULT_RESET_TOLERANCE,
            Some(v) => finite_at(
                loc,
                v,
                "controller.reset_tolerance",
                "a distance >= 0 [rad or m]",
                |t| t >= 0.0,
            )?,
        };
        if let Some(s) = c.and_then(|c| c.sensor.as_ref()) {
            cfg.sensor = self.sensor::<M>(s, task)?;
        }
        if let Some(l) = c.and_then(|c| c.limits.as_ref()) {
            let lim = |v: &Option<SList>, key: &str, what: &str| -> Result<Option<Vector<N>>, Failure> {
                v.as_ref()
                    .map(|v| {
                        list(loc, v, key, N, what, |a| a > 0.0).map(|x| Vector::<N>::from_column_slice(&x))
                    })
                    .transpose()
            };
            cfg.limits = Limits {
                max_velocity: lim(
                    &l.max_velocity,
                    "controller.limits.max_velocity",
                    "a velocity limit > 0 [rad/s]",
                )?,
                max_acceleration: lim(
                    &l.max_acceleration,
                    "controller.limits.max_acceleration",
                    "an acceleration limit > 0 [rad/s²]",
                )?,
            };
        }
        cfg.nullspace = match (&self.raw.nullspace, N > M) {
            (Some(ns), true) => {
                let ns = ns.get_ref();
                let m = |v: &SValue, key: &str| square(loc, v, key, N, true).map(|e| Matrix::<N, N>::from_row_slice(&e));
                Some(
                    NullSpaceGains::new(
                        m(&ns.mass, "nullspace.mass")?,
                        m(&ns.damping, "nullspace.damping")?,
                        m(&ns.stiffness, "nullspace.stiffness")?,
                    )
                    .map_err(|e| self.core(&e))?,
                )
            }
            (None, true) => {
                return Err(self.loc.missing(
                    "nullspace",
                    format!(
                        "is missing: the arm is redundant ({N} joints for {M} task coordinates), so the joint laws need a null-space impedance; give mass, damping and stiffness (a number, {N} diagonal values or an {N}×{N} matrix each)"
                    ),
                ))
            }
            (Some(ns), false) => {
                return Err(loc.err(
                    IMPMAP_OUT_OF_RANGE,
                    &ns.span(),
                    "nullspace",
                    format!("the arm is not redundant ({N} joints for {M} task coordinates), so it has no null space; remove [nullspace]"),
                ))
            }
            (None, false) => None,
        };
        let tracking = match c.and_then(|c| c.tracking.as_ref()) {
            None => None,
            Some(t) => {
                if task == Task::Planar {
                    return Err(loc.err(
                        IMPMAP_OUT_OF_RANGE,
                        &t.span(),
                        "controller.tracking",
                        "the tracking torque needs the arm's inertias, which only a URDF model has",
                    ));
                }
                let t = t.get_ref();
                let kp = per_joint(
                    loc,
                    &t.stiffness,
                    "controller.tracking.stiffness",
                    N,
                    "a joint stiffness K_p >= 0 [N·m/rad]",
                )?;
                let kd = per_joint(
                    loc,
                    &t.damping,
                    "controller.tracking.damping",
                    N,
                    "a joint damping K_d >= 0 [N·m·s/rad]",
                )?;
                let gravity = match &t.gravity {
                    None => GRAVITY,
                    Some(g) => Vector::<3>::from_column_slice(&list(
                        loc,
                        g,
                        "controller.tracking.gravity",
                        3,
                        "the gravity vector in base axes [m/s²]",
                        |_| true,
                    )?),
                };
                Some(Tracking {
                    kp: Vector::<N>::from_column_slice(&kp),
                    kd: Vector::<N>::from_column_slice(&kd),
                    gravity,
                })
            }
        };
        Ok((
            cfg,
            Extras {
                tracking,
                reset_tolerance,
            },
        ))
    }

    /// `[controller.sensor]` for an `M`-dimensional task: six axes for a pose, `M` for the
    /// others (whose wrench input is already the force at the tip in base axes).
    fn sensor<const M: usize>(&self, s: &RawSensor, task: Task) -> Result<SensorConfig<M>, Failure> {
        let loc = &self.loc;
        let t = "controller.sensor";
        let mut sensor = SensorConfig::<M>::default();
        let pose_only = |v: Option<Range<usize>>, key: &str| -> Result<(), Failure> {
            match v {
                Some(span) if task != Task::Pose => Err(loc.err(
                    IMPMAP_OUT_OF_RANGE,
                    &span,
                    key,
                    format!("a sensor mount and tool need a pose task (the tip's rotation); this model's task is \"{}\", whose wrench input is the force at the tip in base axes", task.name()),
                )),
                _ => Ok(()),
            }
        };
        pose_only(
            s.mount_rpy_deg.as_ref().map(Spanned::span),
            "controller.sensor.mount_rpy_deg",
        )?;
        pose_only(
            s.mount_offset.as_ref().map(Spanned::span),
            "controller.sensor.mount_offset",
        )?;
        pose_only(
            s.tool_mass.as_ref().map(Spanned::span),
            "controller.sensor.tool_mass",
        )?;
        pose_only(
            s.tool_com.as_ref().map(Spanned::span),
            "controller.sensor.tool_com",
        )?;
        let v3 = |v: &Option<SList>, key: &str, what: &str| -> Result<Vector<3>, Failure> {
            Ok(match v {
                None => Vector::<3>::zeros(),
                Some(v) => Vector::<3>::from_column_slice(&list(loc, v, key, 3, what, |_| true)?),
            })
        };
        if task == Task::Pose
            && (s.mount_rpy_deg.is_some() || s.mount_offset.is_some() || s.tool_mass.is_some())
        {
            let rpy = v3(
                &s.mount_rpy_deg,
                "controller.sensor.mount_rpy_deg",
                "roll, pitch, yaw [deg] of the sensor in the tip frame",
            )?;
            sensor.mount = Some(SensorMount {
                rotation: if s.mount_rpy_deg.is_some() {
                    so3::from_rpy(rpy[0].to_radians(), rpy[1].to_radians(), rpy[2].to_radians())
                } else {
                    Matrix::<3, 3>::identity()
                },
                offset: v3(
                    &s.mount_offset,
                    "controller.sensor.mount_offset",
                    "the sensor origin [x, y, z] in the tip frame [m]",
                )?,
            });
        }
        match (&s.tool_mass, &s.tool_com) {
            (None, Some(c)) => {
                return Err(loc.err(
                    IMPMAP_PARSE,
                    &c.span(),
                    "controller.sensor.tool_com",
                    "a tool centre of mass needs tool_mass; give both or neither",
                ))
            }
            (Some(m), _) => {
                sensor.tool = Some(Tool {
                    mass: *m.get_ref(),
                    com: v3(
                        &s.tool_com,
                        "controller.sensor.tool_com",
                        "the tool's centre of mass [x, y, z] in the sensor frame [m]",
                    )?,
                });
            }
            (None, None) => {}
        }
        let vm = |v: &SList, key: &str, what: &str| -> Result<Vector<M>, Failure> {
            Ok(Vector::<M>::from_column_slice(&list(
                loc,
                v,
                key,
                M,
                what,
                |_| true,
            )?))
        };
        if let Some(b) = &s.bias {
            sensor.bias = Some(vm(
                b,
                &format!("{t}.bias"),
                "the bias per axis, sensor axes [N, N·m]",
            )?);
        }
        if let Some(f) = &s.cutoff_hz {
            sensor.cutoff_hz = Some(*f.get_ref());
        }
        if let Some(d) = &s.dead_band {
            sensor.dead_band = Some(vm(
                d,
                &format!("{t}.dead_band"),
                "dead-band widths per base axis [N, N·m], each >= 0",
            )?);
        }
        if let Some(k) = &s.keep_axes {
            let items = k.get_ref();
            if items.len() != M {
                return Err(loc.err(
                    IMPMAP_DIMENSION,
                    &k.span(),
                    "controller.sensor.keep_axes",
                    format!(
                        "has {} entries; expected {M} booleans, one per base axis",
                        items.len()
                    ),
                ));
            }
            sensor.keep_axes = Some(std::array::from_fn(|i| *items[i].get_ref()));
        }
        if let Some(m) = &s.max_force {
            sensor.max_force = Some(*m.get_ref());
        }
        sensor.validate().map_err(|e| self.core(&e.within("sensor")))?;
        Ok(sensor)
    }

    /// A core construction error of the controller model, at its key.
    pub(crate) fn model_error(&self, e: &impmap::Error) -> Failure {
        match e {
            impmap::Error::Singular { .. } => {
                let mut f = self.loc.err(
                    IMPMAP_SINGULAR,
                    &self.span_of("equilibrium.joints"),
                    "equilibrium.joints",
                    format!("{e}; move the joints away from the singular configuration"),
                );
                f.status = IMPMAP_SINGULAR;
                f
            }
            impmap::Error::InvalidGain { .. } => {
                let mut f = self.core(e);
                f.status = IMPMAP_GAIN;
                f
            }
            other => self.core(other),
        }
    }
}
