//! The browser's entry points of impmap: the explorer page (`web/`) hands its state over as
//! JSON and gets back the comparison of CIC, SMM, CCT and LDMM computed by the core library —
//! the same code `impmap simulate` runs, compiled to WebAssembly — with no formula in
//! JavaScript.
//!
//! - [`state`]: the page's state (kept in its URL) and its validation;
//! - [`run`]: one run: sampled series and the summary with the keys of `summary.json`;
//! - [`geometry`]: the arm's points and the pose for a dragged tip, for drawing;
//! - [`toml`]: the state as a scenario file `impmap simulate` reproduces exactly;
//! - [`closed_loop`]: the closed loop of `impmap experiment` (hand, sensor, controller, arm,
//!   CIC twin) built from the state and stepped a few cycles per call ([`LoopEngine`]).
//!
//! On one platform the engine and `impmap simulate` on the exported file agree bit for bit
//! (`crates/impmap-app/tests/explorer_export.rs`). In a browser, `sin` and `cos` come from
//! Rust's own libm compiled into the module rather than the native C library, which may round
//! a few of them differently in the last bit: a handful of summary numbers then differ by an
//! ulp or two (relative 1e-15), never in a printed digit (the browser test checks both).
//!
//! No entry point panics on user input: every problem comes back as `{"ok": false, "field",
//! "message"}` for the page to show.

pub mod closed_loop;
pub mod geometry;
pub mod run;
pub mod state;
pub mod toml;

use serde::Serialize;
use state::{State, StateError};
use wasm_bindgen::prelude::wasm_bindgen;

/// What [`Explorer::run`] answers, as JSON.
#[derive(Serialize)]
struct RunReply<'a> {
    ok: bool,
    summary: &'a run::Summary,
    /// Column names of [`Explorer::data`].
    columns: &'a [String],
    samples: usize,
    /// `X₀` \[m\].
    x0: [f64; 2],
    /// θ₀ \[rad\].
    q0: [f64; 2],
    /// Outer and inner reach of the arm \[m\].
    reach: [f64; 2],
    /// Base, elbow and tip of the arm at θ₀ \[m\].
    arm0: Vec<[f64; 2]>,
    /// What `impmap check` would warn about.
    warnings: &'a [String],
}

#[derive(Serialize)]
struct ErrorReply<'a> {
    ok: bool,
    field: &'a str,
    message: &'a str,
}

fn error_json(e: &StateError) -> String {
    serde_json::to_string(&ErrorReply {
        ok: false,
        field: &e.field,
        message: &e.message,
    })
    .unwrap_or_else(|_| r#"{"ok":false,"field":"state","message":"internal error"}"#.into())
}

/// The explorer's engine: runs a state and keeps the last successful run's series.
#[wasm_bindgen]
#[derive(Default)]
pub struct Explorer {
    last: Option<run::Outcome>,
    data: Vec<f64>,
}

#[wasm_bindgen]
impl Explorer {
    /// An engine with no run yet.
    #[wasm_bindgen(constructor)]
    #[must_use]
    pub fn new() -> Explorer {
        Explorer::default()
    }

    /// Runs the state `state_json`. Answers `{"ok": true, "summary", "columns", "samples",
    /// "x0", "q0", "reach"}` (the series are in [`Explorer::data`]), or `{"ok": false,
    /// "field", "message"}`, in which case the previous run is kept.
    pub fn run(&mut self, state_json: &str) -> String {
        match self.run_state(state_json) {
            Ok(reply) => reply,
            Err(e) => error_json(&e),
        }
    }

    /// The last run's series, column after column (`samples` values each, in the order of
    /// `columns`); empty before the first run.
    #[must_use]
    pub fn data(&self) -> Vec<f64> {
        self.data.clone()
    }
}

impl Explorer {
    /// [`Explorer::run`], typed.
    ///
    /// # Errors
    /// The first offending value of the state.
    pub fn run_state(&mut self, state_json: &str) -> Result<String, StateError> {
        let state = State::from_json(state_json)?;
        let setup = state::validate(&state)?;
        let outcome = run::run(&setup).map_err(|e| StateError {
            field: "state".into(),
            message: e.to_string(),
        })?;
        let reply = RunReply {
            ok: true,
            summary: &outcome.summary,
            columns: &outcome.series.names,
            samples: outcome.summary.samples,
            x0: outcome.x0,
            q0: [setup.equilibrium[0], setup.equilibrium[1]],
            reach: [setup.arm.reach(), setup.arm.inner_reach()],
            arm0: setup.arm.joint_positions(&setup.equilibrium),
            warnings: &setup.warnings,
        };
        let json = serde_json::to_string(&reply).map_err(|e| StateError {
            field: "state".into(),
            message: e.to_string(),
        })?;
        self.data = outcome.series.columns.concat();
        self.last = Some(outcome);
        Ok(json)
    }

    /// The last successful run.
    #[must_use]
    pub fn last(&self) -> Option<&run::Outcome> {
        self.last.as_ref()
    }
}

/// The canonical scenario's state (spec §5), as JSON.
#[wasm_bindgen]
#[must_use]
pub fn canonical_state() -> String {
    State::canonical().to_json()
}

/// The scenario file of `state_json`: `{"ok": true, "toml"}` or `{"ok": false, "field",
/// "message"}`.
#[wasm_bindgen]
#[must_use]
pub fn scenario_toml(state_json: &str) -> String {
    #[derive(Serialize)]
    struct Reply {
        ok: bool,
        toml: String,
    }
    match State::from_json(state_json).and_then(|s| toml::scenario_toml(&s)) {
        Ok(toml) => serde_json::to_string(&Reply { ok: true, toml }).unwrap_or_default(),
        Err(e) => error_json(&e),
    }
}

/// Checks `state_json` without running it: `{"ok": true}` or `{"ok": false, "field",
/// "message"}`.
#[wasm_bindgen]
#[must_use]
pub fn check_state(state_json: &str) -> String {
    match State::from_json(state_json).and_then(|s| state::validate(&s)) {
        Ok(_) => r#"{"ok":true}"#.into(),
        Err(e) => error_json(&e),
    }
}

/// `D_x` \[N·s/m\] giving every mode of the state's `M_x`, `K_x` the damping ratio `zeta`, as
/// `{"ok": true, "damping": [[…], […]]}` or an error reply.
#[wasm_bindgen]
#[must_use]
pub fn damping_for_ratio(state_json: &str, zeta: f64) -> String {
    match State::from_json(state_json).and_then(|s| state::damping_for_ratio(&s.gains, zeta)) {
        Ok(d) => format!(
            r#"{{"ok":true,"damping":[[{},{}],[{},{}]]}}"#,
            json_number(d[(0, 0)]),
            json_number(d[(0, 1)]),
            json_number(d[(1, 0)]),
            json_number(d[(1, 1)])
        ),
        Err(e) => error_json(&e),
    }
}

fn json_number(x: f64) -> String {
    serde_json::to_string(&x).unwrap_or_else(|_| "null".into())
}

/// The core library's version (the `impmap` crate this build uses).
#[wasm_bindgen]
#[must_use]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").into()
}

/// Base, elbow and tip \[m\] of the state's arm at `(q1, q2)` \[deg\]: `{"ok": true,
/// "points": [[x, y], …]}` or an error reply.
#[wasm_bindgen]
#[must_use]
pub fn arm_points(state_json: &str, q1_deg: f64, q2_deg: f64) -> String {
    match State::from_json(state_json).and_then(|s| geometry::arm_points(&s, [q1_deg, q2_deg])) {
        Ok(p) => serde_json::to_string(&serde_json::json!({"ok": true, "points": p})).unwrap_or_default(),
        Err(e) => error_json(&e),
    }
}

/// The equilibrium \[deg\] that puts the tip of the state's arm at `(x, y)` \[m\] (on the
/// current elbow branch): `{"ok": true, "joints_deg": [q1, q2]}` or an error reply.
#[wasm_bindgen]
#[must_use]
pub fn equilibrium_for_tip(state_json: &str, x: f64, y: f64) -> String {
    match State::from_json(state_json).and_then(|s| geometry::equilibrium_for_tip(&s, [x, y])) {
        Ok(q) => serde_json::to_string(&serde_json::json!({"ok": true, "joints_deg": q})).unwrap_or_default(),
        Err(e) => error_json(&e),
    }
}

/// The closed loop of the explorer's state (see [`closed_loop`]), stepped by the page a few
/// control cycles per call.
#[wasm_bindgen]
#[derive(Default)]
pub struct LoopEngine {
    inner: closed_loop::ClosedLoop,
}

#[wasm_bindgen]
impl LoopEngine {
    /// An engine with no loop yet.
    #[wasm_bindgen(constructor)]
    #[must_use]
    pub fn new() -> LoopEngine {
        LoopEngine::default()
    }

    /// Builds the loop of the state `state_json` with the options `options_json` (JSON of
    /// [`closed_loop::LoopOptions`], `""` or `{}` for the embedded experiment's) at rest at
    /// θ₀. Answers `{"ok": true, "columns", "initial"}` (`initial`: sample 0, one value per
    /// column of [`closed_loop::COLUMNS`]), or `{"ok": false, "field", "message"}`, in which
    /// case the previous loop is kept.
    pub fn start(&mut self, state_json: &str, options_json: &str) -> String {
        match self.inner.start(state_json, options_json) {
            Ok(initial) => serde_json::to_string(&serde_json::json!({
                "ok": true,
                "columns": closed_loop::COLUMNS,
                "initial": initial,
            }))
            .unwrap_or_default(),
            Err(e) => error_json(&e),
        }
    }

    /// Up to `cycles` further control cycles (at most [`closed_loop::MAX_CYCLES_PER_CALL`]):
    /// their samples row after row, each row the columns of [`closed_loop::COLUMNS`] (base
    /// frame, SI units). Fewer rows once the loop has stopped ([`LoopEngine::failure`]); empty
    /// before [`LoopEngine::start`].
    pub fn step(&mut self, cycles: usize) -> Vec<f64> {
        self.inner.step(cycles)
    }

    /// Why the loop stopped, or `""` while it runs.
    #[must_use]
    pub fn failure(&self) -> String {
        self.inner.failure().unwrap_or_default()
    }

    /// Control cycles done since the last successful [`LoopEngine::start`].
    #[must_use]
    pub fn cycles(&self) -> usize {
        self.inner.cycles()
    }
}
