//! `report.html` of `impmap experiment`: the setup, the comparison of every run with its CIC
//! twin, the timing, the experiment file and every figure, in one self-contained page (the
//! figures' SVGs are inlined), in the style of the simulation's report ([`crate::simulate::report`]).

use super::config::Experiment;
use super::run::RunSeries;
use super::summary::ExperimentSummary;
use crate::error::AppResult;
use crate::io::output::write_atomic;
use crate::render::figure::Figure;
use crate::render::html::{
    close_page, escape, figure_nav, num, open_page, provenance_line, read_svgs, sci, short, REPORT_FILE,
};
use std::fmt::Write as _;
use std::path::Path;

/// Writes `report.html` into `dir`, atomically: the tables from the typed `summary`, and
/// `summary_json` (the text of `summary.json`) verbatim at the end; `every` is the runs'
/// thinning for the figures ([`super::stream::StreamedRun::every`]).
///
/// # Errors
/// [`AppError::Io`] when a figure cannot be read or the report cannot be written.
pub fn write_report(
    exp: &Experiment,
    runs: &[RunSeries],
    summary: &ExperimentSummary,
    figures: &[Figure],
    summary_json: &str,
    every: usize,
    dir: &Path,
) -> AppResult<()> {
    let svgs = read_svgs(figures)?;
    let mut html = render(exp, runs, summary, figures, &svgs, summary_json);
    if every > 1 {
        let points = runs.iter().map(RunSeries::len).max().unwrap_or(0);
        let note = format!(
            "<p>Each run has {} samples, one per control cycle{}; the statistics cover every cycle.</p>\n",
            exp.cycles() + 1,
            crate::render::html::thinned_text(every, points).replace(
                "timeseries.csv has all",
                "timeseries.csv has a row every output interval"
            ),
        );
        if let Some(at) = html.find("<p>Each method runs separately") {
            html.insert_str(at, &note);
        }
    }
    write_atomic(&dir.join(REPORT_FILE), html.as_bytes())
}

fn render(
    exp: &Experiment,
    runs: &[RunSeries],
    summary: &ExperimentSummary,
    figures: &[Figure],
    svgs: &[String],
    summary_json: &str,
) -> String {
    let mut h = String::with_capacity(svgs.iter().map(String::len).sum::<usize>() + 16_384);
    let name = escape(&exp.name);
    open_page(
        &mut h,
        &format!("impmap experiment: {name}"),
        &format!("impmap experiment: {name}"),
    );
    if !exp.description.is_empty() {
        let _ = writeln!(h, "<p>{}</p>", escape(&exp.description));
    }
    let [l1, l2] = *exp.robot.link_lengths();
    let p = &exp.plant;
    let g = exp.gains.impedance();
    let u = exp.hand.direction;
    let _ = writeln!(
        h,
        "<p class=\"sub\">Planar 2R arm, l₁ = {} m, l₂ = {} m, θ₀ = ({}°, {}°); M_x = diag({}, {}) kg, \
         D_x = diag({}, {}) N·s/m, K_x = diag({}, {}) N/m; push along u = ({}, {}); {} plant, \
         position controller {} with ω_n = ({}, {}) rad/s, ζ = ({}, {}); control every {} s, plant step {} s; \
         impedance models by {} with h = {} s; {} s per run.</p>",
        short(l1),
        short(l2),
        short(exp.equilibrium[0].to_degrees()),
        short(exp.equilibrium[1].to_degrees()),
        short(g.mass[(0, 0)]),
        short(g.mass[(1, 1)]),
        short(g.damping[(0, 0)]),
        short(g.damping[(1, 1)]),
        short(g.stiffness[(0, 0)]),
        short(g.stiffness[(1, 1)]),
        short(u[0]),
        short(u[1]),
        p.kind.name(),
        p.position.law.name(),
        short(p.position.gains.natural_frequency[0]),
        short(p.position.gains.natural_frequency[1]),
        short(p.position.gains.damping_ratio[0]),
        short(p.position.gains.damping_ratio[1]),
        short(p.timing.control_period),
        short(p.timing.plant_step),
        escape(&summary.solver),
        short(summary.step),
        short(exp.end_time),
    );
    provenance_line(&mut h, &summary.provenance);
    h.push_str(
        "<p>Each method runs separately, so each run has its own force history; each is compared \
         with the CIC response to its own processed force (its <em>CIC twin</em>). The actual error \
         X(θ) − X_twin is the mapping's error plus the position controller's tracking; the command \
         error X(θ_cmd) − X_twin is the mapping's alone.</p>\n",
    );
    figure_nav(&mut h, figures);
    h.push_str(
        "<h2>Against the CIC twin</h2>\n<table>\n<tr><th>method</th><th>max |e| [m]</th>\
         <th>max |e<sub>x</sub>| [m]</th><th>max |e<sub>y</sub>| [m]</th><th>max |e<sub>cmd</sub>| [m]</th>\
         <th>max off-axis drift [m]</th><th>peak |f| [N]</th><th>max |θ_cmd − θ| [rad]</th>\
         <th>held cycles</th><th>failure</th></tr>\n",
    );
    for r in runs {
        let label = super::run::mode_label(r.mode);
        let Some(s) = summary.models.get(label) else {
            continue;
        };
        let _ = write!(h, "<tr><td>{label}</td>");
        for v in [
            s.max_error_norm,
            s.max_error_x,
            s.max_error_y,
            s.max_command_error_norm,
            s.max_off_axis_drift,
        ] {
            let _ = write!(h, "<td>{}</td>", sci(v));
        }
        let _ = write!(
            h,
            "<td>{}</td><td>{}</td><td>{}</td>",
            num(s.peak_force),
            sci(s.max_tracking_error),
            s.held_cycles
        );
        match &s.failure {
            None => h.push_str("<td class=\"ok\">none</td>"),
            Some(f) => {
                let _ = write!(
                    h,
                    "<td class=\"fail\">at t = {} s: {}</td>",
                    num(f.time),
                    escape(&f.reason)
                );
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n<table>\n");
    for (label, v) in [
        ("Integration time (all runs)", summary.timing.integration_seconds),
        ("Total time", summary.timing.total_seconds),
    ] {
        let _ = writeln!(h, "<tr><td>{label}</td><td>{} s</td></tr>", num(v));
    }
    h.push_str("</table>\n");
    close_page(&mut h, "Experiment", &exp.toml, figures, svgs, summary_json);
    h
}
