//! The one-page HTML report of a sweep: what was swept, the cell counts, each joint model's
//! worst and median cells and failure counts, every figure inlined, the sweep file and
//! `summary.json`. Self-contained, and without dates, so equal sweeps give equal reports.

use super::figures::length_label;
use crate::error::AppResult;
use crate::io::output::write_atomic;
use crate::render::figure::Figure;
use crate::render::html::{close_page, escape, figure_nav, open_page, read_svgs, sci, REPORT_FILE};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// Writes `report.html` into `dir` from the summary `s` (its JSON value), the figures, the
/// summary text and the sweep file's text.
///
/// # Errors
/// [`crate::error::AppError::Io`] when a figure cannot be read or the report written.
pub fn write_report(
    s: &Value,
    figures: &[Figure],
    summary_json: &str,
    sweep_toml: &str,
    dir: &Path,
) -> AppResult<()> {
    let svgs = read_svgs(figures)?;
    let name = s["name"].as_str().unwrap_or("sweep");
    let mut h = String::new();
    open_page(
        &mut h,
        &escape(&format!("impmap sweep: {name}")),
        &escape(&format!("Sweep: {name}")),
    );
    let _ = writeln!(
        h,
        "<p class=\"sub\">impmap {} · input {} (SHA-256 {}).</p>",
        escape(s["impmap_version"].as_str().unwrap_or("")),
        escape(s["input"]["file"].as_str().unwrap_or("")),
        escape(s["input"]["sha256"].as_str().unwrap_or(""))
    );
    if let Some(d) = s["description"].as_str().filter(|d| !d.is_empty()) {
        let _ = writeln!(h, "<p>{}</p>", escape(d));
    }
    figure_nav(&mut h, figures);
    let c = &s["cells"];
    let _ = writeln!(
        h,
        "<h2>Cells</h2>\n<p>{} cells run ({} model-steps), {} skipped outside the reachable workspace. Pose grid: {}; solver {}, {} s per cell. The CIC reference failed in {} cells and left the workspace in {}.</p>",
        c["done"], c["model_steps"],
        if c["skipped_unreachable"].is_null() { &c["skipped_outside_workspace"] } else { &c["skipped_unreachable"] },
        escape(s["axes"]["pose"]["kind"].as_str().unwrap_or("")),
        escape(s["solver"].as_str().unwrap_or("")),
        s["end_time"],
        s["cic"]["failed_cells"], s["cic"]["left_workspace_cells"]
    );
    if let Some(u) = s["unreachable"].as_array().filter(|u| !u.is_empty()) {
        let _ = writeln!(
            h,
            "<h2>Unreachable tip targets</h2>\n<p>{} target(s) of the grid have no usable joint solution at the fixed orientation; their cells are not run.</p>\n<table>\n<tr><th>pose</th><th>target [m]</th><th>reason</th></tr>",
            u.len()
        );
        for p in u.iter().take(50) {
            let t: Vec<String> = p["target"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .map(|v| format!("{:.4}", v.as_f64().unwrap_or(f64::NAN)))
                        .collect()
                })
                .unwrap_or_default();
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>({})</td><td>{}</td></tr>",
                p["pose"],
                t.join(", "),
                escape(p["reason"].as_str().unwrap_or(""))
            );
        }
        if u.len() > 50 {
            let _ = writeln!(
                h,
                "<tr><td colspan=\"3\">… {} more in summary.json</td></tr>",
                u.len() - 50
            );
        }
        h.push_str("</table>\n");
    }
    let thresholds: Vec<f64> = s["thresholds"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    let rotation = s["models"]
        .as_object()
        .is_some_and(|m| m.values().any(|v| v.get("worst_max_rotation_error").is_some()));
    h.push_str("<h2>Models</h2>\n<table>\n<tr><th>model</th><th>worst max error [m]</th><th>at cell</th><th>median max error [m]</th>");
    if rotation {
        h.push_str("<th>worst max rotation error [rad]</th>");
    }
    h.push_str("<th>failed cells</th><th>cells without equilibrium</th>");
    for t in &thresholds {
        let _ = write!(h, "<th>cells &gt; {}</th>", escape(&length_label(*t)));
    }
    h.push_str("</tr>\n");
    if let Some(models) = s["models"].as_object() {
        for (m, v) in models {
            let cell = |w: &Value| -> String {
                if w.is_null() {
                    return "–".into();
                }
                if let Some(t) = w["target"].as_array() {
                    let c = |i: usize| t.get(i).and_then(Value::as_f64).unwrap_or(f64::NAN);
                    return format!(
                        "{} (tip at ({:.3}, {:.3}, {:.3}) m, {} N)",
                        w["cell"],
                        c(0),
                        c(1),
                        c(2),
                        w["amplitude"]
                    );
                }
                format!(
                    "{} (θ₀ = ({:.1}°, {:.1}°), {} N at {}°)",
                    w["cell"],
                    w["q_deg"][0].as_f64().unwrap_or(f64::NAN),
                    w["q_deg"][1].as_f64().unwrap_or(f64::NAN),
                    w["amplitude"],
                    w["direction_deg"]
                )
            };
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td>",
                escape(&m.to_uppercase()),
                sci(v["worst"]["max_error"].as_f64().unwrap_or(f64::NAN)),
                escape(&cell(&v["worst"])),
                sci(v["median"]["max_error"].as_f64().unwrap_or(f64::NAN)),
            );
            if rotation {
                let _ = write!(
                    h,
                    "<td>{}</td>",
                    sci(v["worst_max_rotation_error"].as_f64().unwrap_or(f64::NAN))
                );
            }
            let _ = write!(
                h,
                "<td>{}</td><td>{}</td>",
                v["failed_cells"], v["no_equilibrium_cells"]
            );
            if let Some(over) = v["cells_over_threshold"].as_array() {
                for o in over {
                    let _ = write!(h, "<td>{}</td>", o["cells"]);
                }
            }
            h.push_str("</tr>\n");
        }
    }
    h.push_str("</table>\n");
    close_page(&mut h, "Sweep file", sweep_toml, figures, &svgs, summary_json);
    write_atomic(&dir.join(REPORT_FILE), h.as_bytes())
}
