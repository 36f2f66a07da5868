//! One run of the explorer: the CIC reference and SMM, CCT, LDMM side by side
//! ([`impmap::sim::Comparison`]), sampled at the output interval into columns, and the summary
//! with the field names and numbers of the `models` block of `summary.json`.
//!
//! The loop is the one of `impmap simulate`: one output stride of `Comparison::step` calls,
//! then a sample of every live model, so the statistics (taken over every step by the core)
//! are the command line's bit for bit.

use crate::state::Setup;
use impmap::force::{ForceInput, ForceProfile};
use impmap::mapping::Method;
use impmap::robot::{KinematicState, PlanarArm, SerialChain};
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::Vector;
use serde::Serialize;
use std::collections::BTreeMap;

/// When and why a model stopped (`failure` in `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailureSummary {
    /// Start time of the step that could not be completed \[s\].
    pub time: f64,
    /// What went wrong.
    pub reason: String,
}

/// Error maxima over one force window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WindowSummary {
    /// Window start \[s\].
    pub start: f64,
    /// Window end \[s\].
    pub end: f64,
    /// `max ‖e‖` over the steps in the window \[m\].
    pub max_error_norm: f64,
    /// `max |e_x|` \[m\].
    pub max_error_x: f64,
    /// `max |e_y|` \[m\].
    pub max_error_y: f64,
}

/// One joint model's entry under `models`, as in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelSummary {
    /// `max ‖X − X_CIC‖` over every integration step \[m\].
    pub max_error_norm: f64,
    /// `max |x − x_CIC|` \[m\].
    pub max_error_x: f64,
    /// `max |y − y_CIC|` \[m\].
    pub max_error_y: f64,
    /// The same maxima per force window.
    pub windows: Vec<WindowSummary>,
    /// `‖X − X_CIC‖` at the last completed step \[m\].
    pub final_error_norm: f64,
    /// Smallest singularity measure seen.
    pub min_singularity_measure: f64,
    /// `null`, or when and why the model stopped.
    pub failure: Option<FailureSummary>,
    /// `false` when the CIC reference stopped: nothing can be compared with it, so every error
    /// above is `null` (NaN).
    pub comparable: bool,
}

/// The `cic` entry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CicSummary {
    /// `max ‖X_CIC − X₀‖` over every step \[m\].
    pub peak_displacement: f64,
    /// `null` unless the reference diverged.
    pub failure: Option<FailureSummary>,
    /// When the reference first left the arm's reachable workspace \[s\], else `null`.
    pub left_workspace_at: Option<f64>,
}

/// The gains, as rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GainsSummary {
    /// `M_x` \[kg\].
    pub mass: [[f64; 2]; 2],
    /// `D_x` \[N·s/m\].
    pub damping: [[f64; 2]; 2],
    /// `K_x` \[N/m\].
    pub stiffness: [[f64; 2]; 2],
}

/// The run's summary: the keys of `summary.json` without `provenance` and `timing` (wall
/// times are measured by the page).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Robot kind.
    pub robot: String,
    /// `[l₁, l₂]` \[m\].
    pub link_lengths: [f64; 2],
    /// The gains used (`D_x` from the damping ratio when one is set).
    pub gains: GainsSummary,
    /// Solver name.
    pub solver: String,
    /// Step h \[s\].
    pub step: f64,
    /// Integration steps taken.
    pub steps: u64,
    /// End time \[s\].
    pub end_time: f64,
    /// Output interval \[s\].
    pub output_interval: f64,
    /// Samples recorded (the rows `timeseries.csv` would have).
    pub samples: usize,
    /// The reference.
    pub cic: CicSummary,
    /// Joint models by label (`SMM`, `CCT`, `LDMM`).
    pub models: BTreeMap<String, ModelSummary>,
}

/// Sampled series, one value per sample in each column. A model's columns are `NaN` from its
/// failure on, and every model's error is `NaN` once CIC has failed.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Column names, in order: `t`, `Fx`, `Fy`, `cic_x`, `cic_y`, then per model `m` (`smm`,
    /// `cct`, `ldmm`): `m_x`, `m_y`, `m_elbow_x`, `m_elbow_y` (the elbow joint), `m_ex`, `m_ey`, `m_q1`, `m_q2`, `m_sing`, `m_M11` …
    /// `m_M22`, `m_D11` … `m_D22`, `m_K11` … `m_K22` (the names of `timeseries.csv`).
    pub names: Vec<String>,
    /// The columns, each `samples` long, in the order of `names`.
    pub columns: Vec<Vec<f64>>,
}

/// Per-model quantities in the order of [`Series::names`].
const MODEL_COLUMNS: [&str; 21] = [
    "x", "y", "elbow_x", "elbow_y", "ex", "ey", "q1", "q2", "sing", "M11", "M12", "M21", "M22", "D11", "D12",
    "D21", "D22", "K11", "K12", "K21", "K22",
];

/// A run's outcome.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The summary.
    pub summary: Summary,
    /// The sampled series.
    pub series: Series,
    /// `X₀` \[m\].
    pub x0: [f64; 2],
}

/// The explorer's scenario name (also the exported file's).
pub const SCENARIO_NAME: &str = "explorer";

/// Runs `setup` to its end time.
///
/// # Errors
/// The core's error when the comparison cannot be built (a validated setup never has one).
pub fn run(setup: &Setup) -> impmap::Result<Outcome> {
    let cfg = ComparisonConfig {
        robot: setup.arm,
        gains: setup.gains,
        equilibrium: setup.equilibrium,
        methods: Method::ALL.to_vec(),
        solver: setup.solver,
        step: setup.step,
        singularity_threshold: setup.singularity_threshold,
        windows: setup.windows(),
    };
    let mut sim: Comparison<PlanarArm<2>, ForceProfile<2>, 2, 2> = Comparison::new(cfg, setup.force.clone())?;
    let samples = (setup.steps / setup.stride + 1) as usize;
    let mut names: Vec<String> = ["t", "Fx", "Fy", "cic_x", "cic_y"].map(String::from).to_vec();
    for m in Method::ALL {
        names.extend(MODEL_COLUMNS.iter().map(|c| format!("{}_{c}", m.name())));
    }
    let mut columns = vec![Vec::with_capacity(samples); names.len()];
    let mut kin = KinematicState::default();
    sample(&sim, &mut columns, &mut kin);
    let mut done = 0;
    while done < setup.steps {
        let chunk = setup.stride.min(setup.steps - done);
        for _ in 0..chunk {
            sim.step();
        }
        done += chunk;
        if done % setup.stride == 0 {
            sample(&sim, &mut columns, &mut kin);
        }
    }

    let failure = |f: &impmap::sim::Failure| FailureSummary {
        time: f.time,
        reason: f.error.to_string(),
    };
    let windows = setup.windows();
    let models = sim
        .lanes()
        .iter()
        .map(|lane| {
            let s = lane.stats();
            let summary = ModelSummary {
                max_error_norm: s.max_error_norm,
                max_error_x: s.max_error_abs[0],
                max_error_y: s.max_error_abs[1],
                windows: windows
                    .iter()
                    .zip(&s.window_max)
                    .map(|(&(start, end), (n, a))| WindowSummary {
                        start,
                        end,
                        max_error_norm: *n,
                        max_error_x: a[0],
                        max_error_y: a[1],
                    })
                    .collect(),
                final_error_norm: s.final_error_norm,
                min_singularity_measure: s.min_singularity_measure,
                failure: lane.failure().map(|f| FailureSummary {
                    time: f.time,
                    reason: f.reason(sim.cic_left_workspace()),
                }),
                comparable: sim.cic_failure().is_none(),
            };
            let summary = if summary.comparable {
                summary
            } else {
                not_comparable(summary)
            };
            (lane.method().label().to_string(), summary)
        })
        .collect();
    let rows = |m: &impmap::Matrix<2, 2>| [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]];
    let x0 = *sim.equilibrium_task();
    let summary = Summary {
        scenario: SCENARIO_NAME.into(),
        robot: setup.robot_kind.name().into(),
        link_lengths: *setup.arm.link_lengths(),
        gains: GainsSummary {
            mass: rows(setup.gains.mass()),
            damping: rows(setup.gains.damping()),
            stiffness: rows(setup.gains.stiffness()),
        },
        solver: setup.solver.name().into(),
        step: setup.step,
        steps: sim.steps_done(),
        end_time: setup.end_time,
        output_interval: setup.output_interval,
        samples: columns[0].len(),
        cic: CicSummary {
            peak_displacement: sim.cic_peak_displacement(),
            failure: sim.cic_failure().map(failure),
            left_workspace_at: sim.cic_left_workspace(),
        },
        models,
    };
    Ok(Outcome {
        summary,
        series: Series { names, columns },
        x0: [x0[0], x0[1]],
    })
}

/// `m` with every error against the (failed) reference replaced by NaN (`null` in JSON), as
/// `summary.json` has it.
fn not_comparable(mut m: ModelSummary) -> ModelSummary {
    m.max_error_norm = f64::NAN;
    m.max_error_x = f64::NAN;
    m.max_error_y = f64::NAN;
    m.final_error_norm = f64::NAN;
    for w in &mut m.windows {
        w.max_error_norm = f64::NAN;
        w.max_error_x = f64::NAN;
        w.max_error_y = f64::NAN;
    }
    m
}

/// Appends one sample at the comparison's current time (as `impmap simulate` records one).
fn sample(
    sim: &Comparison<PlanarArm<2>, ForceProfile<2>, 2, 2>,
    cols: &mut [Vec<f64>],
    kin: &mut KinematicState<2, 2, Vector<2>>,
) {
    let t = sim.time();
    let f = sim.force().force(t);
    let x_cic = sim.cic_failure().is_none().then(|| sim.cic_position());
    let nan = f64::NAN;
    let reference = [
        t,
        f[0],
        f[1],
        x_cic.map_or(nan, |x| x[0]),
        x_cic.map_or(nan, |x| x[1]),
    ];
    for (c, v) in cols.iter_mut().zip(reference) {
        c.push(v);
    }
    let robot = sim.robot();
    for (k, lane) in sim.lanes().iter().enumerate() {
        let out = &mut cols[5 + k * MODEL_COLUMNS.len()..5 + (k + 1) * MODEL_COLUMNS.len()];
        if lane.failure().is_some() {
            for c in out.iter_mut() {
                c.push(nan);
            }
            continue;
        }
        let st = lane.state();
        let imp = sim.impedance(lane, &f, kin);
        let e = x_cic.map_or(Vector::<2>::repeat(nan), |c| robot.task_error(&kin.x, &c));
        let measure = robot.singularity_measure(&kin.j);
        let k_s = imp.stiffness.as_slice();
        // `as_slice` is column-major (nalgebra); the columns are row-major like the CSV's.
        let m = &imp.mass;
        let d = &imp.damping;
        let elbow = robot.joint_positions(&st.pos)[1];
        let values = [
            kin.x[0],
            kin.x[1],
            elbow[0],
            elbow[1],
            e[0],
            e[1],
            st.pos[0],
            st.pos[1],
            measure,
            m[(0, 0)],
            m[(0, 1)],
            m[(1, 0)],
            m[(1, 1)],
            d[(0, 0)],
            d[(0, 1)],
            d[(1, 0)],
            d[(1, 1)],
            k_s[0],
            k_s[2],
            k_s[1],
            k_s[3],
        ];
        for (c, v) in out.iter_mut().zip(values) {
            c.push(v);
        }
    }
}
