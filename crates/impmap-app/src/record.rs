//! What one simulation run produced, sampled at the output interval: the data every exporter
//! (CSV, JSON, figures, report) reads. Exporters run after the integration loop, never in it.
//!
//! All positions are in the robot base frame; 2×2 matrices are stored row-major as
//! `[a11, a12, a21, a22]`.

use impmap::mapping::Method;
use serde::Serialize;

/// Time series of one joint model (SMM, CCT or LDMM), one entry per output sample.
#[derive(Debug, Clone, Default)]
pub struct ModelSeries {
    /// Joint positions `θ` [rad].
    pub q: Vec<[f64; 2]>,
    /// Joint velocities `θ̇` [rad/s].
    pub qd: Vec<[f64; 2]>,
    /// End-effector position `X(θ)` [m].
    pub x: Vec<[f64; 2]>,
    /// Error against CIC, `X_model − X_CIC` [m].
    pub error: Vec<[f64; 2]>,
    /// Normalised singularity measure (`|sin θ₂|` for the 2R arm).
    pub singularity: Vec<f64>,
    /// `M_θ = Jᵀ M_x J`, row-major [kg·m²].
    pub mass: Vec<[f64; 4]>,
    /// `D_θ`, row-major [N·m·s/rad] (LDMM: `Jᵀ D_x J + Jᵀ M_x J̇`).
    pub damping: Vec<[f64; 4]>,
    /// `K_θ` [N·m/rad] (SMM, CCT) or LDMM's quasi-stiffness `K'_θ = Jᵀ K_x` [N], row-major.
    pub stiffness: Vec<[f64; 4]>,
}

impl ModelSeries {
    /// Empty series with room for `n` samples in every column.
    #[must_use]
    pub fn with_capacity(n: usize) -> Self {
        Self {
            q: Vec::with_capacity(n),
            qd: Vec::with_capacity(n),
            x: Vec::with_capacity(n),
            error: Vec::with_capacity(n),
            singularity: Vec::with_capacity(n),
            mass: Vec::with_capacity(n),
            damping: Vec::with_capacity(n),
            stiffness: Vec::with_capacity(n),
        }
    }

    /// Number of samples (every column has this length).
    #[must_use]
    pub fn len(&self) -> usize {
        self.q.len()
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
    /// Link lengths `l₁, l₂` [m].
    pub link_lengths: [f64; 2],
    /// Equilibrium joint positions `θ₀` [rad].
    pub q0: [f64; 2],
    /// Equilibrium end-effector position `X₀` [m].
    pub x0: [f64; 2],
    /// Output sample times [s].
    pub t: Vec<f64>,
    /// External force `F` at each sample [N].
    pub force: Vec<[f64; 2]>,
    /// CIC end-effector position at each sample [m].
    pub cic_x: Vec<[f64; 2]>,
    /// The joint models, in the scenario's order.
    pub models: Vec<ModelRecord>,
}
