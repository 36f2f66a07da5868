//! The one-page HTML report of a run: the scenario, the summary table, the peak CIC
//! displacement, the timing and every figure, in one self-contained file (the figures' SVGs
//! are inlined, so nothing else is needed to view it).

use crate::error::{AppError, AppResult};
use crate::io::output::write_atomic;
use crate::io::provenance::Provenance;
use crate::plots::Figure;
use crate::record::{FailureRecord, RunRecord};
use crate::summary::Summary;
use std::fmt::Write as _;
use std::path::Path;

/// File name of the report inside the output folder.
pub const REPORT_FILE: &str = "report.html";

/// Writes `report.html` into `dir`, atomically.
///
/// - `rec`: the run (name, robot, equilibrium pose, models in order);
/// - `figures`: the figures written by [`crate::plots::write_figures`]; each SVG is read back and
///   inlined under its title;
/// - `summary`: the run's summary; its provenance, setup, per-model errors and windows, the CIC
///   peak displacement and the timing are tabulated;
/// - `summary_json`: the text of `summary.json`, included verbatim at the end;
/// - `scenario_toml`: the scenario's source text, shown escaped.
///
/// # Errors
/// [`AppError::Io`] when a figure cannot be read or the report cannot be written.
pub fn write_report(
    rec: &RunRecord,
    figures: &[Figure],
    summary: &Summary,
    summary_json: &str,
    scenario_toml: &str,
    dir: &Path,
) -> AppResult<()> {
    let svgs = read_svgs(figures)?;
    let html = render_html(rec, figures, &svgs, summary, summary_json, scenario_toml);
    write_atomic(&dir.join(REPORT_FILE), html.as_bytes())
}

pub(crate) const STYLE: &str = "
body { font-family: 'DejaVu Sans', Helvetica, Arial, sans-serif; color: #222; margin: 0; background: #f4f5f7; }
main { max-width: 980px; margin: 0 auto; padding: 24px 28px 48px; background: #fff; }
h1 { font-size: 1.7em; margin: 0.2em 0 0.1em; }
h2 { font-size: 1.25em; margin-top: 1.8em; border-bottom: 1px solid #ddd; padding-bottom: 0.2em; }
p.sub { color: #555; margin-top: 0; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.95em; }
th, td { border: 1px solid #d5d8dc; padding: 0.35em 0.7em; text-align: right; }
th { background: #eef0f3; }
td:first-child, th:first-child { text-align: left; font-weight: bold; }
td.fail { color: #b00020; text-align: left; }
td.ok { color: #2a7a2a; text-align: left; }
pre { background: #f7f7f9; border: 1px solid #e1e1e8; padding: 0.8em; overflow-x: auto; font-size: 0.88em; white-space: pre-wrap; overflow-wrap: anywhere; }
figure { margin: 1.4em 0; }
figure svg { width: 100%; height: auto; display: block; border: 1px solid #eee; }
figcaption { font-weight: bold; margin-bottom: 0.4em; }
nav { line-height: 1.8; }
nav a { margin-right: 0.8em; white-space: nowrap; }
";

/// Reads back the SVG of every figure, to inline it.
///
/// # Errors
/// [`AppError::Io`] naming the figure that cannot be read.
pub(crate) fn read_svgs(figures: &[Figure]) -> AppResult<Vec<String>> {
    figures
        .iter()
        .map(|f| {
            std::fs::read_to_string(&f.svg).map_err(|source| AppError::Io {
                path: f.svg.clone(),
                source,
            })
        })
        .collect()
}

/// Opens a report page: the HTML head with `title` and [`STYLE`], then the `<h1>` `heading`
/// (both already escaped).
pub(crate) fn open_page(h: &mut String, title: &str, heading: &str) {
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<main>\n"
    );
    let _ = writeln!(h, "<h1>{heading}</h1>");
}

/// The line of links to every figure (nothing when there are none).
pub(crate) fn figure_nav(h: &mut String, figures: &[Figure]) {
    if figures.is_empty() {
        return;
    }
    h.push_str("<nav>Figures: ");
    for f in figures {
        let _ = write!(
            h,
            "<a href=\"#fig-{0}\" title=\"{1}\">{0}</a> ",
            escape(&f.name),
            escape(&f.title)
        );
    }
    h.push_str("</nav>\n");
}

/// The provenance paragraph of a report: version, commit, date and input.
pub(crate) fn provenance_line(h: &mut String, p: &Provenance) {
    let _ = writeln!(h, "<p class=\"sub\">{}.</p>", escape(&p.line()));
}

/// Closes a report page: the input file `source` (escaped) under `source_heading`, every
/// figure with its inlined SVG, the text of `summary.json` folded away, and the closing tags.
pub(crate) fn close_page(
    h: &mut String,
    source_heading: &str,
    source: &str,
    figures: &[Figure],
    svgs: &[String],
    summary_json: &str,
) {
    let _ = write!(h, "<h2>{source_heading}</h2>\n<pre>");
    h.push_str(&escape(source));
    h.push_str("</pre>\n");

    if !figures.is_empty() {
        h.push_str("<h2>Figures</h2>\n");
    }
    for (f, svg) in figures.iter().zip(svgs) {
        let _ = writeln!(
            h,
            "<figure id=\"fig-{}\">\n<figcaption>{}</figcaption>",
            escape(&f.name),
            escape(&f.title)
        );
        h.push_str(strip_xml_prolog(svg));
        h.push_str("\n</figure>\n");
    }

    h.push_str("<h2>summary.json</h2>\n<details><summary>Show</summary>\n<pre>");
    h.push_str(&escape(summary_json.trim_end()));
    h.push_str("</pre>\n</details>\n</main>\n</body>\n</html>\n");
}

/// Builds the page.
fn render_html(
    rec: &RunRecord,
    figures: &[Figure],
    svgs: &[String],
    summary: &Summary,
    summary_json: &str,
    scenario: &str,
) -> String {
    let mut h = String::with_capacity(svgs.iter().map(String::len).sum::<usize>() + 16_384);
    let name = escape(&rec.name);
    open_page(
        &mut h,
        &format!("impmap report: {name}"),
        &format!("impmap run: {name}"),
    );
    let g = &summary.gains;
    let links: Vec<String> = rec
        .link_lengths
        .iter()
        .enumerate()
        .map(|(i, &l)| format!("l{} = {} m", subscript(i + 1), short(l)))
        .collect();
    let joined = |v: &[f64], f: fn(f64) -> f64, sep: &str| {
        v.iter().map(|&a| short(f(a))).collect::<Vec<_>>().join(sep)
    };
    let _ = writeln!(
        h,
        "<p class=\"sub\">Planar {}R arm, {}; equilibrium θ₀ = ({}°), \
         X₀ = ({} m); M_x = {} kg, D_x = {} N·s/m, K_x = {} N/m; {} with h = {} s, \
         {} steps; {} output samples over t ∈ [{} s, {} s]{}.</p>",
        rec.n_joints,
        links.join(", "),
        joined(&rec.q0, f64::to_degrees, "°, "),
        joined(&rec.x0, |x| x, " m, "),
        matrix_text(&g.mass),
        matrix_text(&g.damping),
        matrix_text(&g.stiffness),
        escape(&summary.solver),
        short(summary.step),
        summary.steps,
        rec.rows,
        short(rec.t.first().copied().unwrap_or(0.0)),
        short(rec.t.last().copied().unwrap_or(0.0)),
        thinned(rec),
    );
    provenance_line(&mut h, &summary.provenance);
    figure_nav(&mut h, figures);

    h.push_str("<h2>Summary</h2>\n");
    summary_table(&mut h, rec, summary);
    windows_table(&mut h, rec, summary);
    h.push_str("<table>\n");
    for (label, v, unit) in [
        (
            "CIC peak displacement max |X − X₀|",
            summary.cic.peak_displacement,
            "m",
        ),
        ("Integration time", summary.timing.integration_seconds, "s"),
        ("Total time", summary.timing.total_seconds, "s"),
    ] {
        let _ = writeln!(h, "<tr><td>{label}</td><td>{} {unit}</td></tr>", num(v));
    }
    if let Some(f) = &summary.cic.failure {
        let _ = writeln!(
            h,
            "<tr><td>CIC reference</td><td class=\"fail\">{}</td></tr>",
            failure_text(f)
        );
    }
    if let Some(t) = summary.cic.left_workspace_at {
        let _ = writeln!(
            h,
            "<tr><td>CIC reference</td><td class=\"fail\">{}</td></tr>",
            left_workspace_text(t)
        );
    }
    h.push_str("</table>\n");

    close_page(&mut h, "Scenario", scenario, figures, svgs, summary_json);
    h
}

/// `diag(a, b, …)` for a diagonal matrix given by its rows, `[[a, b], [c, d]]` otherwise.
fn matrix_text(m: &[Vec<f64>]) -> String {
    let diagonal = m
        .iter()
        .enumerate()
        .all(|(i, r)| r.iter().enumerate().all(|(j, &v)| i == j || v == 0.0));
    if diagonal {
        let d: Vec<String> = m.iter().enumerate().map(|(i, r)| short(r[i])).collect();
        format!("diag({})", d.join(", "))
    } else {
        let r: Vec<String> = m
            .iter()
            .map(|r| format!("[{}]", r.iter().map(|&v| short(v)).collect::<Vec<_>>().join(", ")))
            .collect();
        format!("[{}]", r.join(", "))
    }
}

/// `n` in Unicode subscript digits (`12` → `₁₂`).
fn subscript(n: usize) -> String {
    n.to_string()
        .chars()
        .map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c))
        .collect()
}

/// The labels of the run's models in its order, then any other entry of the summary.
fn labels(rec: &RunRecord, summary: &Summary) -> Vec<String> {
    let mut labels: Vec<String> = rec.models.iter().map(|m| m.method.label().to_string()).collect();
    for k in summary.models.keys() {
        if !labels.contains(k) {
            labels.push(k.clone());
        }
    }
    labels
}

/// The table of methods × error maxima, final error, minimum singularity measure and failure.
fn summary_table(h: &mut String, rec: &RunRecord, summary: &Summary) {
    h.push_str(
        "<table>\n<tr><th>method</th><th>max |e| [m]</th><th>max |e<sub>x</sub>| [m]</th>\
         <th>max |e<sub>y</sub>| [m]</th><th>final |e| [m]</th><th>min singularity</th>\
         <th>failure</th></tr>\n",
    );
    for label in labels(rec, summary) {
        let _ = write!(h, "<tr><td>{}</td>", escape(&label));
        let Some(m) = summary.models.get(&label) else {
            h.push_str(&"<td>–</td>".repeat(6));
            h.push_str("</tr>\n");
            continue;
        };
        for v in [
            m.max_error_norm,
            m.max_error_x,
            m.max_error_y,
            m.final_error_norm,
            m.min_singularity_measure,
        ] {
            let _ = write!(h, "<td>{}</td>", sci(v));
        }
        match &m.failure {
            None => h.push_str("<td class=\"ok\">none</td>"),
            Some(f) => {
                let _ = write!(h, "<td class=\"fail\">{}</td>", failure_text(f));
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// The maxima of `‖e‖` per force window, one column per window of the first model that has
/// them; nothing when no model has windows.
fn windows_table(h: &mut String, rec: &RunRecord, summary: &Summary) {
    let labels = labels(rec, summary);
    let Some(header) = labels
        .iter()
        .filter_map(|l| summary.models.get(l))
        .map(|m| &m.windows)
        .find(|w| !w.is_empty())
    else {
        return;
    };
    h.push_str("<table>\n<tr><th>max |e| per force window [m]</th>");
    for w in header {
        let _ = write!(h, "<th>t ∈ [{}, {}] s</th>", short(w.start), short(w.end));
    }
    h.push_str("</tr>\n");
    for label in &labels {
        let Some(m) = summary.models.get(label) else {
            continue;
        };
        let _ = write!(h, "<tr><td>{}</td>", escape(label));
        for k in 0..header.len() {
            let v = m.windows.get(k).map(|w| w.max_error_norm);
            let _ = write!(h, "<td>{}</td>", v.map_or_else(|| "–".to_string(), sci));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// What a reference that left the robot's reachable workspace at `t` [s] means, for a report.
pub(crate) fn left_workspace_text(t: f64) -> String {
    format!(
        "left the robot's reachable workspace at t = {t:.4} s: no joint configuration can follow it from then on"
    )
}

/// `at t = … s: reason` of a failure, escaped.
fn failure_text(f: &FailureRecord) -> String {
    format!("at t = {} s: {}", num(f.time), escape(&f.reason))
}

/// Scientific notation with four significant digits (`1.234e-3`), `0` for zero, `n/a` for a
/// value that is not there (not comparable, `NaN`).
pub(crate) fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else if !v.is_finite() {
        "n/a".to_string()
    } else {
        format!("{v:.3e}")
    }
}

/// Four significant digits: fixed notation for magnitudes in [10⁻², 10⁴), scientific otherwise.
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs();
    if (1e-2..1e4).contains(&mag) {
        let digits = (3 - mag.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        sci(v)
    }
}

/// Up to six significant digits without trailing zeros (`0.4`, `90`, `1.5708`).
pub(crate) fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (5 - v.abs().log10().floor() as i32).clamp(0, 17) as usize;
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// Escapes text for HTML element content and attribute values.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// The SVG without an `<?xml …?>` prolog, which is not allowed inside HTML.
pub(crate) fn strip_xml_prolog(svg: &str) -> &str {
    let s = svg.trim_start();
    if s.starts_with("<?xml") {
        s.find("?>").map_or(s, |i| s[i + 2..].trim_start())
    } else {
        s
    }
}

/// `"; the figures show every k-th"` when the record was thinned for the figures, else nothing.
pub(crate) fn thinned(rec: &RunRecord) -> String {
    thinned_text(rec.every, rec.len())
}

/// `"; the figures show every k-th of them (n points), timeseries.csv has all"` when `every`
/// is above 1, else nothing.
pub(crate) fn thinned_text(every: usize, points: usize) -> String {
    if every > 1 {
        format!(
            "; the figures show every {} of them ({points} points), timeseries.csv has all",
            ordinal(every),
        )
    } else {
        String::new()
    }
}

fn ordinal(k: usize) -> String {
    let suffix = match (k % 10, k % 100) {
        (1, r) if r != 11 => "st",
        (2, r) if r != 12 => "nd",
        (3, r) if r != 13 => "rd",
        _ => "th",
    };
    format!("{k}{suffix}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::provenance::InputRecord;
    use crate::plots::tests::synthetic_record;
    use crate::plots::write_figures;
    use crate::summary::{CicSummary, GainsSummary, ModelSummary, TimingSummary, WindowSummary};
    use std::collections::BTreeMap;

    fn model(
        norm: f64,
        x: f64,
        y: f64,
        fin: f64,
        sing: f64,
        failure: Option<FailureRecord>,
        windows: Vec<WindowSummary>,
    ) -> ModelSummary {
        ModelSummary {
            max_error_norm: norm,
            max_error_x: x,
            max_error_y: y,
            windows,
            final_error_norm: fin,
            min_singularity_measure: sing,
            failure,
            comparable: true,
        }
    }

    fn window(start: f64, end: f64, n: f64) -> WindowSummary {
        WindowSummary {
            start,
            end,
            max_error_norm: n,
            max_error_x: n,
            max_error_y: n,
        }
    }

    /// A summary with no models.
    fn empty_summary() -> Summary {
        let diag = |a: f64| vec![vec![a, 0.0], vec![0.0, a]];
        Summary {
            provenance: Provenance::now(
                "simulate",
                InputRecord {
                    kind: "scenario".into(),
                    file: "a.toml".into(),
                    text: String::new(),
                    log: None,
                },
            ),
            scenario: "synthetic".into(),
            robot: "fum-scara".into(),
            link_lengths: vec![0.4, 0.3],
            gains: GainsSummary {
                mass: diag(25.0),
                damping: diag(125.0),
                stiffness: diag(50.0),
            },
            solver: "ode3".into(),
            step: 1e-4,
            steps: 200_000,
            end_time: 20.0,
            output_interval: 0.01,
            samples: 2001,
            cic: CicSummary {
                peak_displacement: 0.19996,
                failure: None,
                left_workspace_at: None,
            },
            models: BTreeMap::new(),
            timing: TimingSummary {
                integration_seconds: 0.0625,
                total_seconds: 0.75,
            },
        }
    }

    fn summary() -> Summary {
        let mut s = empty_summary();
        s.models.insert(
            "SMM".into(),
            model(
                0.001234,
                0.0009876,
                0.0005,
                2.5e-7,
                0.8125,
                None,
                vec![window(0.0, 10.0, 0.001234), window(10.0, 20.0, 0.000321)],
            ),
        );
        s.models.insert(
            "CCT".into(),
            model(
                0.0421,
                0.03,
                0.02,
                0.0421,
                0.000731,
                Some(FailureRecord {
                    time: 4.0,
                    reason: "singularity <measure> below 1e-3".into(),
                }),
                Vec::new(),
            ),
        );
        s
    }

    #[test]
    fn report_holds_scenario_table_and_every_figure() {
        let rec = synthetic_record();
        let dir = tempfile::tempdir().expect("tempdir");
        let figures = write_figures(&rec, dir.path()).expect("figures");
        let toml = "name = \"a & b\"\n[force]\nkind = \"<sin2>\"\n";
        write_report(&rec, &figures, &summary(), "{\"models\": {}}", toml, dir.path()).expect("report");
        let html = std::fs::read_to_string(dir.path().join(REPORT_FILE)).expect("html");

        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(html.trim_end().ends_with("</html>"));
        // Scenario, escaped.
        assert!(html.contains("name = &quot;a &amp; b&quot;"));
        assert!(html.contains("kind = &quot;&lt;sin2&gt;&quot;"));
        assert!(!html.contains("<sin2>"));
        // Every figure: title as caption and its SVG inlined.
        assert_eq!(html.matches("<figure id=").count(), figures.len());
        assert_eq!(html.matches("<svg").count(), figures.len());
        for f in &figures {
            assert!(
                html.contains(&format!("<figcaption>{}</figcaption>", escape(&f.title))),
                "{}",
                f.name
            );
        }
        // Summary numbers.
        for s in [
            "1.234e-3", "9.876e-4", "5.000e-4", "2.500e-7", "8.125e-1", "4.210e-2", "7.310e-4",
        ] {
            assert!(html.contains(&format!("<td>{s}</td>")), "{s}");
        }
        assert!(html.contains("at t = 4.000 s: singularity &lt;measure&gt; below 1e-3"));
        assert!(html.contains("0.2000 m"), "peak displacement");
        assert!(
            html.contains("<th>t ∈ [0, 10] s</th><th>t ∈ [10, 20] s</th>"),
            "window header"
        );
        assert!(
            html.contains("<tr><td>SMM</td><td>1.234e-3</td><td>3.210e-4</td></tr>"),
            "windows"
        );
        assert!(
            html.contains("l₁ = 0.4 m, l₂ = 0.3 m; equilibrium θ₀ = (0°, 90°)"),
            "robot line"
        );
        assert!(html.contains("0.06250 s") && html.contains("0.7500 s"), "timing");
        // LDMM is in the run but not in the summary: its cells show as missing.
        let ldmm_row = html.split("<tr><td>LDMM</td>").nth(1).expect("LDMM row");
        let ldmm_row = ldmm_row.split("</tr>").next().expect("row end");
        assert!(ldmm_row.starts_with("<td>–</td><td>–</td>"), "{ldmm_row}");
        // Setup and provenance in the header; summary.json verbatim.
        assert!(html.contains("M_x = diag(25, 25) kg, D_x = diag(125, 125) N·s/m, K_x = diag(50, 50) N/m; ode3 with h = 0.0001 s"));
        assert!(html.contains(&format!("impmap {}", crate::io::provenance::VERSION)));
        assert!(html.contains("{&quot;models&quot;: {}}"));
        assert!(html.contains("white-space: pre-wrap"));
        // Self-contained: no external references.
        assert!(!html.contains("src=\"") && !html.contains("<link"));
        // Only the figures and the report in the folder (written atomically, no leftovers).
        let n = std::fs::read_dir(dir.path()).expect("dir").count();
        assert_eq!(n, 2 * figures.len() + 1);
    }

    #[test]
    fn tolerates_an_empty_summary() {
        let rec = synthetic_record();
        let dir = tempfile::tempdir().expect("tempdir");
        write_report(&rec, &[], &empty_summary(), "{}", "", dir.path()).expect("report");
        let html = std::fs::read_to_string(dir.path().join(REPORT_FILE)).expect("html");
        for m in ["SMM", "CCT", "LDMM"] {
            assert!(html.contains(&format!("<tr><td>{m}</td><td>–</td>")), "{m}");
        }
    }

    #[test]
    fn number_formats() {
        assert_eq!(sci(0.001234), "1.234e-3");
        assert_eq!(sci(0.0), "0");
        assert_eq!(num(0.19996), "0.2000");
        assert_eq!(num(0.4), "0.4000");
        assert_eq!(num(90.0), "90.00");
        assert_eq!(num(12346.0), "1.235e4");
        assert_eq!(num(2e-5), "2.000e-5");
        assert_eq!(short(0.4), "0.4");
        assert_eq!(short(std::f64::consts::FRAC_PI_2.to_degrees()), "90");
        assert_eq!(short(1.234567), "1.23457");
        assert_eq!(short(-1e-7), "-0.0000001");
        assert_eq!(short(20.0), "20");
        assert_eq!(strip_xml_prolog("<?xml version=\"1.0\"?>\n<svg/>"), "<svg/>");
    }
}
