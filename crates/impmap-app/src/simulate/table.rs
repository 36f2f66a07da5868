//! The run summary as a plain-text table for the terminal (`impmap paper`, `impmap simulate`).

use crate::render::text::{render, sci};
use crate::simulate::summary::Summary;

/// The terminal summary of a run: one row per joint model (max error norm, x, y against CIC,
/// min singularity measure, failure), then the CIC peak displacement and the wall times.
#[must_use]
pub fn summary_table(s: &Summary, total_seconds: f64, order: &[impmap::mapping::Method]) -> String {
    let mut rows = vec![vec![
        "model".to_string(),
        "max ‖e‖ [m]".into(),
        "max |ex| [m]".into(),
        "max |ey| [m]".into(),
        "min |sin θ2|".into(),
        "failure".into(),
    ]];
    for method in order {
        let Some(m) = s.models.get(method.label()) else {
            continue;
        };
        rows.push(vec![
            method.label().to_string(),
            sci(m.max_error_norm),
            sci(m.max_error_x),
            sci(m.max_error_y),
            format!("{:.4}", m.min_singularity_measure),
            m.failure
                .as_ref()
                .map_or_else(|| "—".to_string(), |f| format!("stopped at t = {:.4} s", f.time)),
        ]);
    }
    let mut out = format!(
        "scenario `{}`: {} steps of {} with h = {} s\n\n",
        s.scenario, s.steps, s.solver, s.step
    );
    out.push_str(&render(&rows, 1));
    out.push_str(&format!(
        "CIC peak displacement max ‖X − X0‖ = {} m{}\n",
        sci(s.cic.peak_displacement),
        s.cic.failure.as_ref().map_or_else(String::new, |f| format!(
            " (CIC failed at t = {:.4} s: {})",
            f.time, f.reason
        ))
    ));
    if let Some(t) = s.cic.left_workspace_at {
        out.push_str(&format!(
            "the CIC reference left the robot's reachable workspace at t = {t:.4} s: no joint model can follow it from then on\n"
        ));
    }
    out.push_str(&format!(
        "wall time: integration {:.3} s, total {:.3} s\n",
        s.timing.integration_seconds, total_seconds
    ));
    out
}
