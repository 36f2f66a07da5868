//! What one simulation run produced, sampled at the output interval: the data every exporter
//! (CSV, JSON, figures, report) reads. Exporters run after the integration loop, never in it.
//!
//! The record is columnar and its widths are chosen at run time: a chain with `N` joints and an
//! `M`-dimensional task stores `N` numbers per sample for `θ` and `θ̇`, `M` for the task
//! coordinates, `N·N` for `M_θ` and `D_θ`, and `N·N` (SMM, CCT) or `N·M` (LDMM's
//! quasi-stiffness) for the stiffness. Each quantity is one flat `Vec<f64>`, sample after
//! sample; matrices are stored row-major. Only [`ModelSeries::push`] and
//! [`RunRecord::push_reference`] are generic over `(N, M)`; everything that reads a record
//! (CSV, figures, summary) works from the run-time widths, so no exporter is written per size.
//!
//! All positions are in the robot base frame.

use impmap::mapping::{JointImpedance, JointStiffness, Method};
use impmap::{Matrix, Vector};
use serde::Serialize;

/// Appends the elements of `m` to `out`, row by row.
pub fn push_row_major<const R: usize, const C: usize>(out: &mut Vec<f64>, m: &Matrix<R, C>) {
    for i in 0..R {
        for j in 0..C {
            out.push(m[(i, j)]);
        }
    }
}

/// The elements of `m`, row-major, as an array of `L = R·C` numbers.
///
/// # Panics
/// If `L ≠ R·C`.
#[must_use]
pub fn row_major<const R: usize, const C: usize, const L: usize>(m: &Matrix<R, C>) -> [f64; L] {
    assert_eq!(L, R * C, "array length");
    std::array::from_fn(|k| m[(k / C, k % C)])
}

/// The rows of `m`, as nested vectors (the JSON form of a matrix).
#[must_use]
pub fn rows<const R: usize, const C: usize>(m: &Matrix<R, C>) -> Vec<Vec<f64>> {
    (0..R).map(|i| (0..C).map(|j| m[(i, j)]).collect()).collect()
}

/// Which matrix of a joint model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatrixKind {
    /// `K_θ` (SMM, CCT) or LDMM's quasi-stiffness `K'_θ = Jᵀ K_x`.
    Stiffness,
    /// `D_θ`.
    Damping,
    /// `M_θ`.
    Mass,
}

/// Time series of one joint model (SMM, CCT or LDMM), one entry per output sample.
#[derive(Debug, Clone, Default)]
pub struct ModelSeries {
    /// Number of joints `N`.
    pub n_joints: usize,
    /// Task dimension `M`.
    pub task_dim: usize,
    /// Columns of the stiffness matrix: `N` for `K_θ`, `M` for LDMM's `K'_θ`.
    pub stiffness_cols: usize,
    /// Joint positions `θ` [rad], `N` per sample.
    pub q: Vec<f64>,
    /// Joint velocities `θ̇` [rad/s], `N` per sample.
    pub qd: Vec<f64>,
    /// End-effector task coordinates `X(θ)` [m] (a 6-D pose: position, then rotation vector
    /// [rad], unwrapped from sample to sample so that it stays continuous through the log
    /// map's cut at π: its norm may exceed π), `M` per sample.
    pub x: Vec<f64>,
    /// Error against CIC, `X_model ⊖ X_CIC` [m], `M` per sample.
    pub error: Vec<f64>,
    /// Normalised singularity measure (`|sin θ₂|` for the 2R arm), one per sample.
    pub singularity: Vec<f64>,
    /// `M_θ = Jᵀ M_x J`, `N×N` row-major per sample [kg·m²].
    pub mass: Vec<f64>,
    /// `D_θ`, `N×N` row-major per sample [N·m·s/rad] (LDMM: `Jᵀ D_x J + Jᵀ M_x J̇`).
    pub damping: Vec<f64>,
    /// `K_θ` [N·m/rad] (SMM, CCT, `N×N`) or LDMM's quasi-stiffness `K'_θ = Jᵀ K_x` [N]
    /// (`N×M`), row-major per sample.
    pub stiffness: Vec<f64>,
}

impl ModelSeries {
    /// Empty series of `method` on a chain with `n_joints` joints and a `task_dim`-dimensional
    /// task, with room for `capacity` samples in every column.
    #[must_use]
    pub fn new(method: Method, n_joints: usize, task_dim: usize, capacity: usize) -> Self {
        let (n, m) = (n_joints, task_dim);
        let stiffness_cols = if method == Method::Ldmm { m } else { n };
        Self {
            n_joints: n,
            task_dim: m,
            stiffness_cols,
            q: Vec::with_capacity(capacity * n),
            qd: Vec::with_capacity(capacity * n),
            x: Vec::with_capacity(capacity * m),
            error: Vec::with_capacity(capacity * m),
            singularity: Vec::with_capacity(capacity),
            mass: Vec::with_capacity(capacity * n * n),
            damping: Vec::with_capacity(capacity * n * n),
            stiffness: Vec::with_capacity(capacity * n * stiffness_cols),
        }
    }

    /// Number of samples (every column has this many).
    #[must_use]
    pub fn len(&self) -> usize {
        self.singularity.len()
    }

    /// Appends one sample. The widths must be the series' own (`N = n_joints`,
    /// `M = task_dim`, and a `Quasi` stiffness exactly for LDMM's series).
    ///
    /// # Panics
    /// If the sample's sizes do not match the series' widths (a defect of the caller).
    pub fn push<const N: usize, const M: usize>(
        &mut self,
        q: &Vector<N>,
        qd: &Vector<N>,
        x: &Vector<M>,
        error: &Vector<M>,
        singularity: f64,
        imp: &JointImpedance<N, M>,
    ) {
        assert_eq!((N, M), (self.n_joints, self.task_dim), "sample size");
        self.q.extend_from_slice(q.as_slice());
        self.qd.extend_from_slice(qd.as_slice());
        self.x.extend_from_slice(x.as_slice());
        self.error.extend_from_slice(error.as_slice());
        self.singularity.push(singularity);
        push_row_major(&mut self.mass, &imp.mass);
        push_row_major(&mut self.damping, &imp.damping);
        match &imp.stiffness {
            JointStiffness::Joint(k) => {
                assert_eq!(self.stiffness_cols, N, "joint stiffness width");
                push_row_major(&mut self.stiffness, k);
            }
            JointStiffness::Quasi(k) => {
                assert_eq!(self.stiffness_cols, M, "quasi-stiffness width");
                push_row_major(&mut self.stiffness, k);
            }
        }
    }

    /// Removes every sample, keeping the widths and the allocated room.
    pub fn clear(&mut self) {
        for v in [
            &mut self.q,
            &mut self.qd,
            &mut self.x,
            &mut self.error,
            &mut self.singularity,
            &mut self.mass,
            &mut self.damping,
            &mut self.stiffness,
        ] {
            v.clear();
        }
    }

    /// Appends sample `i` of `from`, a series of the same widths.
    ///
    /// # Panics
    /// If the widths differ or `i` is out of range (a defect of the caller).
    pub fn push_sample_of(&mut self, from: &ModelSeries, i: usize) {
        assert_eq!(
            (self.n_joints, self.task_dim, self.stiffness_cols),
            (from.n_joints, from.task_dim, from.stiffness_cols),
            "series widths"
        );
        let (n, m, c) = (self.n_joints, self.task_dim, self.stiffness_cols);
        let copy = |to: &mut Vec<f64>, src: &[f64], w: usize| to.extend_from_slice(&src[i * w..(i + 1) * w]);
        copy(&mut self.q, &from.q, n);
        copy(&mut self.qd, &from.qd, n);
        copy(&mut self.x, &from.x, m);
        copy(&mut self.error, &from.error, m);
        copy(&mut self.singularity, &from.singularity, 1);
        copy(&mut self.mass, &from.mass, n * n);
        copy(&mut self.damping, &from.damping, n * n);
        copy(&mut self.stiffness, &from.stiffness, n * c);
    }

    /// `θ` at sample `i`.
    #[must_use]
    pub fn q(&self, i: usize) -> &[f64] {
        &self.q[i * self.n_joints..(i + 1) * self.n_joints]
    }

    /// `θ̇` at sample `i`.
    #[must_use]
    pub fn qd(&self, i: usize) -> &[f64] {
        &self.qd[i * self.n_joints..(i + 1) * self.n_joints]
    }

    /// `X(θ)` at sample `i`.
    #[must_use]
    pub fn x(&self, i: usize) -> &[f64] {
        &self.x[i * self.task_dim..(i + 1) * self.task_dim]
    }

    /// The error against CIC at sample `i`.
    #[must_use]
    pub fn error(&self, i: usize) -> &[f64] {
        &self.error[i * self.task_dim..(i + 1) * self.task_dim]
    }

    /// `(rows, cols)` of a matrix.
    #[must_use]
    pub fn shape(&self, kind: MatrixKind) -> (usize, usize) {
        match kind {
            MatrixKind::Stiffness => (self.n_joints, self.stiffness_cols),
            MatrixKind::Damping | MatrixKind::Mass => (self.n_joints, self.n_joints),
        }
    }

    /// The flat row-major column of a matrix, every sample after the other.
    #[must_use]
    pub fn matrices(&self, kind: MatrixKind) -> &[f64] {
        match kind {
            MatrixKind::Stiffness => &self.stiffness,
            MatrixKind::Damping => &self.damping,
            MatrixKind::Mass => &self.mass,
        }
    }

    /// A matrix at sample `i`, row-major.
    #[must_use]
    pub fn matrix(&self, kind: MatrixKind, i: usize) -> &[f64] {
        let (r, c) = self.shape(kind);
        &self.matrices(kind)[i * r * c..(i + 1) * r * c]
    }
}

/// Failure of one model: when and why it stopped.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FailureRecord {
    /// Time at which the model stopped [s].
    pub time: f64,
    /// Why.
    pub reason: String,
}

/// One joint model's series and failure.
#[derive(Debug, Clone)]
pub struct ModelRecord {
    /// The mapping method.
    pub method: Method,
    /// Samples up to the failure (or the end).
    pub series: ModelSeries,
    /// `Some` when the model stopped early.
    pub failure: Option<FailureRecord>,
}

/// Everything a run produced.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// Scenario name.
    pub name: String,
    /// Number of joints `N`.
    pub n_joints: usize,
    /// Task dimension `M`.
    pub task_dim: usize,
    /// Link lengths of the planar chain drawn in the workspace figure [m].
    pub link_lengths: Vec<f64>,
    /// Equilibrium joint positions `θ₀` [rad], `N` of them.
    pub q0: Vec<f64>,
    /// Equilibrium end-effector task coordinates `X₀` [m], `M` of them.
    pub x0: Vec<f64>,
    /// Output sample times [s].
    pub t: Vec<f64>,
    /// External force `F` at each sample [N], `M` per sample.
    pub force: Vec<f64>,
    /// CIC end-effector task coordinates at each sample [m], `M` per sample.
    pub cic_x: Vec<f64>,
    /// Names of the `M` task coordinates, as in the CSV header (`x`, `y` for a 2-D task;
    /// `x, y, z, rx, ry, rz` for a pose; `x1 … xM` unless set, see
    /// [`RunRecord::with_coordinates`]).
    pub coordinates: Vec<String>,
    /// The joint models, in the scenario's order.
    pub models: Vec<ModelRecord>,
    /// Samples the run took in all: the rows of `timeseries.csv`. Equal to `t.len()` unless
    /// the record was streamed and thinned ([`crate::simulate::export::TimeseriesStream`]).
    pub rows: usize,
    /// The record holds every `every`-th sample of the run (and its last); 1 when it holds
    /// them all.
    pub every: usize,
}

impl RunRecord {
    /// An empty record of `methods` on an `(N, M)` chain at rest at `q0` (`N` angles [rad])
    /// with the end-effector at `x0` (`M` coordinates [m]), with room for `capacity` samples.
    #[must_use]
    pub fn new(
        name: &str,
        link_lengths: Vec<f64>,
        q0: &[f64],
        x0: &[f64],
        methods: &[Method],
        capacity: usize,
    ) -> Self {
        let (n, m) = (q0.len(), x0.len());
        Self {
            name: name.to_string(),
            n_joints: n,
            task_dim: m,
            link_lengths,
            q0: q0.to_vec(),
            x0: x0.to_vec(),
            t: Vec::with_capacity(capacity),
            force: Vec::with_capacity(capacity * m),
            cic_x: Vec::with_capacity(capacity * m),
            coordinates: task_coordinate_names(m),
            models: methods
                .iter()
                .map(|&method| ModelRecord {
                    method,
                    series: ModelSeries::new(method, n, m, capacity),
                    failure: None,
                })
                .collect(),
            rows: 0,
            every: 1,
        }
    }

    /// Number of samples held.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no sample is held.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// A record of the same run (name, sizes, models, coordinates) with no samples and room
    /// for `capacity` of them.
    #[must_use]
    pub fn empty_like(&self, capacity: usize) -> Self {
        let methods: Vec<Method> = self.models.iter().map(|m| m.method).collect();
        let mut r = Self::new(
            &self.name,
            self.link_lengths.clone(),
            &self.q0,
            &self.x0,
            &methods,
            capacity,
        );
        r.coordinates = self.coordinates.clone();
        r
    }

    /// Removes every sample (time, force, CIC and every model's), keeping the allocated room.
    pub fn clear_samples(&mut self) {
        self.t.clear();
        self.force.clear();
        self.cic_x.clear();
        for m in &mut self.models {
            m.series.clear();
        }
    }

    /// Appends sample `i` of `from`, a record of the same run: its time, force, CIC position,
    /// and each model's sample where that model still has one (a model that failed has none).
    ///
    /// # Panics
    /// If the records' sizes differ or `i` is out of range (a defect of the caller).
    pub fn push_sample_of(&mut self, from: &RunRecord, i: usize) {
        assert_eq!(self.models.len(), from.models.len(), "models");
        let m = self.task_dim;
        self.t.push(from.t[i]);
        self.force.extend_from_slice(from.force(i));
        self.cic_x.extend_from_slice(&from.cic_x[i * m..(i + 1) * m]);
        for (to, src) in self.models.iter_mut().zip(&from.models) {
            if i < src.series.len() {
                to.series.push_sample_of(&src.series, i);
            }
        }
    }

    /// The same record with task coordinates named `names` (one per task coordinate).
    ///
    /// # Panics
    /// If there are not `M` names (a defect of the caller).
    #[must_use]
    pub fn with_coordinates(mut self, names: Vec<String>) -> Self {
        assert_eq!(names.len(), self.task_dim, "coordinate names");
        self.coordinates = names;
        self
    }

    /// Appends the time, force and CIC position of one sample (the models are pushed on their
    /// own, [`ModelSeries::push`]).
    ///
    /// # Panics
    /// If `M` is not the record's task dimension.
    pub fn push_reference<const M: usize>(&mut self, t: f64, force: &Vector<M>, cic_x: &Vector<M>) {
        assert_eq!(M, self.task_dim, "task dimension");
        self.t.push(t);
        self.rows += 1;
        self.force.extend_from_slice(force.as_slice());
        self.cic_x.extend_from_slice(cic_x.as_slice());
    }

    /// The force at sample `i`.
    #[must_use]
    pub fn force(&self, i: usize) -> &[f64] {
        &self.force[i * self.task_dim..(i + 1) * self.task_dim]
    }

    /// The CIC position at sample `i`.
    #[must_use]
    pub fn cic_x(&self, i: usize) -> &[f64] {
        &self.cic_x[i * self.task_dim..(i + 1) * self.task_dim]
    }
}

/// Names of the `dim` task coordinates: `x`, `y` for a 2-D task, else `x1` … `x<dim>`.
#[must_use]
pub fn task_coordinate_names(dim: usize) -> Vec<String> {
    if dim == 2 {
        vec!["x".to_string(), "y".to_string()]
    } else {
        (1..=dim).map(|i| format!("x{i}")).collect()
    }
}
