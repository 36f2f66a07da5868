//! URDF scenarios (`[robot] urdf = …`): the four models side by side on a 6- or 7-joint arm
//! with a pose, position or planar task, from one file to the same outputs as the planar
//! pipeline — `timeseries.csv`, `summary.json`, `scenario.toml`, figures and `report.html` —
//! written into a staging folder and moved into place together.
//!
//! - `scenario`: the file format and its validation;
//! - `run`: dispatch on the joint count and task, and the sampled record;
//! - `summary`: the summary, `summary.json`;
//! - `figures`: the figure set (three projections, log errors, joints, matrices);
//! - this file: the command and its one-page report.

pub mod figures;
pub mod run;
pub mod scenario;
pub mod summary;

use crate::error::{AppError, AppResult};
use crate::io::output::{write_atomic, Staged};
use crate::render::figure::Figure;
use crate::render::html::{
    close_page, escape, figure_nav, open_page, provenance_line, read_svgs, sci, REPORT_FILE,
};
use scenario::ChainScenario;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;
use summary::ChainSummary;

/// Runs `scn` and writes every output into `out`; prints the summary table.
///
/// Returns the exit code ([`crate::verdict::exit_code`]).
///
/// # Errors
/// Any write or figure error; a model failing is not an error (it is in the summary and the
/// exit code).
pub fn simulate(
    command: &str,
    scn: &ChainScenario,
    out: &Path,
    started: Instant,
    quiet: bool,
) -> AppResult<u8> {
    // The staging folder first: an output folder that cannot be written fails before the run.
    let staged = Staged::new(out)?;
    let dir = staged.dir();
    let csv = dir.join("timeseries.csv");
    let outcome = crate::progress::with_bar(scn.steps(), &scn.name, !quiet, |p| {
        run::run_streamed(scn, p, &csv)
    })?;
    write_atomic(&dir.join("scenario.toml"), scn.toml.as_bytes())?;
    let figures = figures::write_figures(&outcome, dir)?;
    let summary = summary::build(command, scn, &outcome, started.elapsed());
    let value = serde_json::to_value(&summary).map_err(|e| AppError::Usage(format!("summary: {e}")))?;
    let mut json = serde_json::to_vec_pretty(&value).map_err(|e| AppError::Usage(format!("summary: {e}")))?;
    json.push(b'\n');
    let svgs = read_svgs(&figures)?;
    let html = report(
        scn,
        &outcome.record,
        &summary,
        &figures,
        &svgs,
        &String::from_utf8_lossy(&json),
    );
    write_atomic(&dir.join(REPORT_FILE), html.as_bytes())?;
    write_atomic(&dir.join("summary.json"), &json)?;
    staged.commit()?;

    print!("{}", table(&summary, scn));
    for m in &outcome.models {
        if let Some(f) = &m.failure {
            eprintln!(
                "warning: {} stopped at t = {:.4} s: {}",
                m.method, f.time, f.reason
            );
        }
    }
    if let Some(f) = &outcome.cic_failure {
        eprintln!(
            "warning: the CIC reference stopped at t = {:.4} s: {}",
            f.time, f.reason
        );
    }
    if let Some(t) = outcome.cic_rotation_reached_pi {
        eprintln!("warning: {}", rotation_at_pi_text(t));
    }
    println!(
        "wrote {} (timeseries.csv, summary.json, scenario.toml, {} figures, report.html)",
        out.display(),
        figures.len()
    );
    Ok(crate::verdict::exit_code(
        outcome.cic_failure.is_some(),
        outcome.models.iter().any(|m| m.failure.is_some()),
    ))
}

/// A one-paragraph description of a valid URDF scenario (for `impmap check`).
#[must_use]
pub fn check_summary(scn: &ChainScenario) -> String {
    let methods: Vec<&str> = scn.methods.iter().map(|m| m.label()).collect();
    let mut s = format!(
        "OK: {}: scenario `{}`: {} joints of {} from `{}` to `{}`, {} task{}, {} force segment(s), {} with h = {} s to {} s ({} steps), output every {} s, models CIC + {}\n",
        scn.file,
        scn.name,
        scn.dof(),
        scn.urdf.display(),
        scn.base.as_deref().unwrap_or("<root>"),
        scn.tip,
        scn.task.name(),
        if scn.nullspace.is_some() { " with null-space impedance" } else { "" },
        scn.pulses.len(),
        scn.solver,
        scn.step,
        scn.end_time,
        scn.steps(),
        scn.output_interval,
        methods.join(", ")
    );
    let models = scn.methods.len() + 1;
    let _ = writeln!(
        s,
        "    estimated run time ≈ {:.2} s ({} steps × {models} models)",
        crate::progress::estimate_seconds(scn.steps(), models, crate::progress::CHAIN_MODEL_STEP),
        scn.steps()
    );
    if !scn.description.is_empty() {
        let _ = writeln!(s, "    {}", scn.description);
    }
    s
}

/// The terminal table: one row per model, position and (pose) rotation maxima.
fn table(s: &ChainSummary, scn: &ChainScenario) -> String {
    let pose = s.cic.peak_rotation.is_some();
    let mut rows = vec![{
        let mut h = vec!["model".to_string(), "max |p − p_CIC| [m]".to_string()];
        if pose {
            h.push("max rotation error [rad]".into());
        }
        h.extend(["min singularity".to_string(), "status".to_string()]);
        h
    }];
    for m in &scn.methods {
        let Some(ms) = s.models.get(m.label()) else {
            continue;
        };
        let mut r = vec![m.label().to_string(), crate::render::text::sci(ms.max_error_norm)];
        if pose {
            r.push(crate::render::text::sci(
                ms.max_rotation_error.unwrap_or(f64::NAN),
            ));
        }
        r.push(format!("{:.3}", ms.min_singularity_measure));
        r.push(match &ms.failure {
            Some(f) => format!("stopped at t = {:.3} s", f.time),
            None => "ok".into(),
        });
        rows.push(r);
    }
    let mut out = format!(
        "{}: {} joints, {} task, {} h = {} s, {} steps; CIC peak displacement {} m{}\n",
        s.scenario,
        s.robot.n_joints,
        s.robot.task,
        s.solver,
        s.step,
        s.steps,
        crate::render::text::sci(s.cic.peak_displacement),
        s.cic.peak_rotation.map_or_else(String::new, |r| format!(
            ", peak rotation {} rad",
            crate::render::text::sci(r)
        ))
    );
    out.push_str(&crate::render::text::render(&rows, 1));
    if let Some(t) = s.cic.left_workspace_at {
        out.push_str(&format!(
            "the CIC reference left the arm's reach at t = {t:.4} s: no joint model can follow it from then on\n"
        ));
    }
    if let Some(t) = s.cic.rotation_reached_pi_at {
        out.push_str(&format!("{}\n", rotation_at_pi_text(t)));
    }
    out
}

/// What reaching π means for a run's rotation errors (the table's note and the warning).
fn rotation_at_pi_text(t: f64) -> String {
    format!(
        "the CIC reference's rotation error reached π at t = {t:.4} s: π is the cut locus of the log map, where log(R R0ᵀ) jumps from π·u to −π·u (as do the rotation columns of timeseries.csv) and is not differentiable, so the rotation errors against the reference, LDMM's included, are not exact from then on; a smaller moment or a stiffer rotation keeps the reference below π"
    )
}

/// The one-page HTML report.
fn report(
    scn: &ChainScenario,
    rec: &crate::record::RunRecord,
    s: &ChainSummary,
    figures: &[Figure],
    svgs: &[String],
    json: &str,
) -> String {
    let mut h = String::with_capacity(64 * 1024);
    let title = escape(&format!("impmap: {}", s.scenario));
    open_page(&mut h, &title, &title);
    provenance_line(&mut h, &s.provenance);
    let _ = writeln!(
        h,
        "<p class=\"sub\">{} joints ({}) from <code>{}</code> to <code>{}</code> of <code>{}</code>; {} task; solver {} with h = {} s over {} s, {} output samples{}; models CIC + {}.</p>",
        s.robot.n_joints,
        escape(&s.robot.joints.join(", ")),
        escape(s.robot.base.as_deref().unwrap_or("root")),
        escape(&s.robot.tip),
        escape(&scn.urdf.display().to_string()),
        escape(&s.robot.task),
        escape(&s.solver),
        s.step,
        s.end_time,
        rec.rows,
        crate::render::html::thinned(rec),
        escape(&scn.methods.iter().map(|m| m.label()).collect::<Vec<_>>().join(", ")),
    );
    if let Some(t) = s.cic.left_workspace_at {
        let _ = writeln!(
            h,
            "<p class=\"fail\">The CIC reference {}.</p>",
            crate::render::html::left_workspace_text(t)
        );
    }
    if let Some(t) = s.cic.rotation_reached_pi_at {
        let _ = writeln!(h, "<p class=\"fail\">{}.</p>", escape(&rotation_at_pi_text(t)));
    }
    figure_nav(&mut h, figures);
    h.push_str(
        "<h2>Gains</h2>\n<table><tr><th>matrix</th><th>diagonal</th><th>off-diagonal max |·|</th></tr>\n",
    );
    let mut gain_row = |name: &str, m: &[Vec<f64>]| {
        let diag: Vec<String> = (0..m.len()).map(|i| crate::render::html::num(m[i][i])).collect();
        let off = (0..m.len())
            .flat_map(|i| (0..m.len()).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| m[i][j].abs())
            .fold(0.0, f64::max);
        let _ = writeln!(
            h,
            "<tr><td>{name}</td><td>{}</td><td>{}</td></tr>",
            diag.join(", "),
            sci(off)
        );
    };
    gain_row("M_x", &s.gains.mass);
    gain_row("D_x", &s.gains.damping);
    gain_row("K_x", &s.gains.stiffness);
    if let Some(ns) = &s.nullspace {
        gain_row("M_n", &ns.mass);
        gain_row("D_n", &ns.damping);
        gain_row("K_n", &ns.stiffness);
    }
    h.push_str("</table>\n");

    let pose = s.cic.peak_rotation.is_some();
    h.push_str("<h2>Errors against CIC, over every step</h2>\n<table><tr><th>model</th><th>max |p − p<sub>CIC</sub>| [m]</th>");
    if pose {
        h.push_str("<th>max |log(R R<sub>CIC</sub><sup>T</sup>)| [rad]</th>");
    }
    h.push_str("<th>final |p − p<sub>CIC</sub>| [m]</th><th>min singularity</th><th>status</th></tr>\n");
    for m in &scn.methods {
        let Some(ms) = s.models.get(m.label()) else {
            continue;
        };
        let _ = write!(h, "<tr><td>{}</td><td>{}</td>", m.label(), sci(ms.max_error_norm));
        if pose {
            let _ = write!(h, "<td>{}</td>", sci(ms.max_rotation_error.unwrap_or(f64::NAN)));
        }
        let _ = write!(
            h,
            "<td>{}</td><td>{:.3}</td>",
            sci(ms.final_error_norm),
            ms.min_singularity_measure
        );
        match &ms.failure {
            Some(f) => {
                let _ = writeln!(
                    h,
                    "<td class=\"fail\">stopped at t = {:.4} s: {}</td></tr>",
                    f.time,
                    escape(&f.reason)
                );
            }
            None => h.push_str("<td class=\"ok\">ran to the end</td></tr>\n"),
        }
    }
    h.push_str("</table>\n");
    let _ = writeln!(
        h,
        "<p>CIC peak displacement {} m{}.</p>",
        sci(s.cic.peak_displacement),
        s.cic
            .peak_rotation
            .map_or_else(String::new, |r| format!(", peak rotation {} rad", sci(r)))
    );
    close_page(&mut h, "Scenario", &scn.toml, figures, svgs, json);
    h
}
