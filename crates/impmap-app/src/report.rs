//! The one-page HTML report of a run: the scenario, the summary table, the peak CIC
//! displacement, the timing and every figure, in one self-contained file (the figures' SVGs
//! are inlined, so nothing else is needed to view it).

use crate::error::{AppError, AppResult};
use crate::output::write_atomic;
use crate::plots::Figure;
use crate::record::RunRecord;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// File name of the report inside the output folder.
pub const REPORT_FILE: &str = "report.html";

/// Writes `report.html` into `dir`, atomically.
///
/// - `rec`: the run (name, robot, equilibrium pose, models in order);
/// - `figures`: the figures written by [`crate::plots::write_figures`]; each SVG is read back and
///   inlined under its title;
/// - `summary`: the `summary.json` value; `models.<SMM|CCT|LDMM>.{max_error_norm, max_error_x,
///   max_error_y, final_error_norm, min_singularity_measure, failure}`, `cic.peak_displacement`
///   and `timing.{integration_seconds, total_seconds}` are tabulated when present (a missing
///   field shows as "–"), and the whole value is included verbatim at the end;
/// - `scenario_toml`: the scenario's source text, shown escaped.
///
/// # Errors
/// [`AppError::Io`] when a figure cannot be read or the report cannot be written.
pub fn write_report(
    rec: &RunRecord,
    figures: &[Figure],
    summary: &Value,
    scenario_toml: &str,
    dir: &Path,
) -> AppResult<()> {
    let svgs = read_svgs(figures)?;
    let html = render_html(rec, figures, &svgs, summary, scenario_toml);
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
pre { background: #f7f7f9; border: 1px solid #e1e1e8; padding: 0.8em; overflow-x: auto; font-size: 0.88em; }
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

/// Closes a report page: the input file `source` (escaped) under `source_heading`, every
/// figure with its inlined SVG, the `summary.json` value folded away, and the closing tags.
pub(crate) fn close_page(
    h: &mut String,
    source_heading: &str,
    source: &str,
    figures: &[Figure],
    svgs: &[String],
    summary: &Value,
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
    let json = serde_json::to_string_pretty(summary).unwrap_or_else(|_| summary.to_string());
    h.push_str(&escape(&json));
    h.push_str("</pre>\n</details>\n</main>\n</body>\n</html>\n");
}

/// Builds the page.
fn render_html(
    rec: &RunRecord,
    figures: &[Figure],
    svgs: &[String],
    summary: &Value,
    scenario: &str,
) -> String {
    let mut h = String::with_capacity(svgs.iter().map(String::len).sum::<usize>() + 16_384);
    let name = escape(&rec.name);
    open_page(
        &mut h,
        &format!("impmap report: {name}"),
        &format!("impmap run: {name}"),
    );
    let [l1, l2] = rec.link_lengths;
    let _ = writeln!(
        h,
        "<p class=\"sub\">Planar 2R arm, l₁ = {} m, l₂ = {} m; equilibrium θ₀ = ({}°, {}°), \
         X₀ = ({} m, {} m); {} output samples over t ∈ [{} s, {} s].</p>",
        short(l1),
        short(l2),
        short(rec.q0[0].to_degrees()),
        short(rec.q0[1].to_degrees()),
        short(rec.x0[0]),
        short(rec.x0[1]),
        rec.t.len(),
        short(rec.t.first().copied().unwrap_or(0.0)),
        short(rec.t.last().copied().unwrap_or(0.0)),
    );
    figure_nav(&mut h, figures);

    h.push_str("<h2>Summary</h2>\n");
    summary_table(&mut h, rec, summary);
    windows_table(&mut h, rec, summary);
    h.push_str("<table>\n");
    let row = |h: &mut String, label: &str, v: Option<f64>, unit: &str| {
        let cell = v.map_or_else(|| "–".to_string(), |v| format!("{} {unit}", num(v)));
        let _ = writeln!(h, "<tr><td>{label}</td><td>{cell}</td></tr>");
    };
    row(
        &mut h,
        "CIC peak displacement max |X − X₀|",
        get_f64(summary, &["cic", "peak_displacement"]),
        "m",
    );
    row(
        &mut h,
        "Integration time",
        get_f64(summary, &["timing", "integration_seconds"]),
        "s",
    );
    row(
        &mut h,
        "Total time",
        get_f64(summary, &["timing", "total_seconds"]),
        "s",
    );
    h.push_str("</table>\n");

    close_page(&mut h, "Scenario", scenario, figures, svgs, summary);
    h
}

/// The table of methods × error maxima, final error, minimum singularity measure and failure.
fn summary_table(h: &mut String, rec: &RunRecord, summary: &Value) {
    let models = summary.get("models").and_then(Value::as_object);
    // Methods in the run's order, then any other entry of the summary.
    let mut labels: Vec<String> = rec.models.iter().map(|m| m.method.label().to_string()).collect();
    if let Some(map) = models {
        for k in map.keys() {
            if !labels.iter().any(|l| l == k) {
                labels.push(k.clone());
            }
        }
    }
    h.push_str(
        "<table>\n<tr><th>method</th><th>max |e| [m]</th><th>max |e<sub>x</sub>| [m]</th>\
         <th>max |e<sub>y</sub>| [m]</th><th>final |e| [m]</th><th>min singularity</th>\
         <th>failure</th></tr>\n",
    );
    for label in &labels {
        let entry = models.and_then(|m| m.get(label));
        let field = |key: &str| entry.and_then(|e| e.get(key)).and_then(Value::as_f64);
        let _ = write!(h, "<tr><td>{}</td>", escape(label));
        for key in [
            "max_error_norm",
            "max_error_x",
            "max_error_y",
            "final_error_norm",
            "min_singularity_measure",
        ] {
            let _ = write!(h, "<td>{}</td>", field(key).map_or_else(|| "–".to_string(), sci));
        }
        match entry.and_then(|e| e.get("failure")) {
            Some(Value::Null) => h.push_str("<td class=\"ok\">none</td>"),
            Some(f) => {
                let _ = write!(h, "<td class=\"fail\">{}</td>", failure_text(f));
            }
            None => h.push_str("<td>–</td>"),
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// The maxima of `‖e‖` per force window (`models.<label>.windows[k].{start, end,
/// max_error_norm}`), one column per window of the first model that has them; nothing when no
/// model has windows.
fn windows_table(h: &mut String, rec: &RunRecord, summary: &Value) {
    let Some(models) = summary.get("models").and_then(Value::as_object) else {
        return;
    };
    let windows_of = |label: &str| {
        models
            .get(label)
            .and_then(|m| m.get("windows"))
            .and_then(Value::as_array)
    };
    let mut labels: Vec<String> = rec.models.iter().map(|m| m.method.label().to_string()).collect();
    labels.extend(
        models
            .keys()
            .filter(|k| !labels.contains(k))
            .cloned()
            .collect::<Vec<_>>(),
    );
    let Some(header) = labels
        .iter()
        .find_map(|l| windows_of(l).filter(|w| !w.is_empty()))
    else {
        return;
    };
    h.push_str("<table>\n<tr><th>max |e| per force window [m]</th>");
    for w in header {
        let bound = |k: &str| {
            w.get(k)
                .and_then(Value::as_f64)
                .map_or_else(|| "?".to_string(), short)
        };
        let _ = write!(h, "<th>t ∈ [{}, {}] s</th>", bound("start"), bound("end"));
    }
    h.push_str("</tr>\n");
    for label in &labels {
        let Some(ws) = windows_of(label) else { continue };
        let _ = write!(h, "<tr><td>{}</td>", escape(label));
        for k in 0..header.len() {
            let v = ws
                .get(k)
                .and_then(|w| w.get("max_error_norm"))
                .and_then(Value::as_f64);
            let _ = write!(h, "<td>{}</td>", v.map_or_else(|| "–".to_string(), sci));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// `at t = … s: reason` of a failure object `{time, reason}`, escaped.
fn failure_text(f: &Value) -> String {
    let time = f.get("time").and_then(Value::as_f64);
    let reason = f.get("reason").and_then(Value::as_str).unwrap_or("");
    let when = time.map_or_else(String::new, |t| format!("at t = {} s", num(t)));
    let sep = if when.is_empty() || reason.is_empty() {
        ""
    } else {
        ": "
    };
    format!("{when}{sep}{}", escape(reason))
}

/// `summary[path[0]][path[1]]…` as a number.
fn get_f64(v: &Value, path: &[&str]) -> Option<f64> {
    path.iter().try_fold(v, |v, k| v.get(*k))?.as_f64()
}

/// Scientific notation with four significant digits (`1.234e-3`), `0` for zero.
pub(crate) fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::tests::synthetic_record;
    use crate::plots::write_figures;
    use serde_json::json;

    fn summary() -> Value {
        json!({
            "models": {
                "SMM": {"max_error_norm": 0.001234, "max_error_x": 0.0009876, "max_error_y": 0.0005,
                        "final_error_norm": 2.5e-7, "min_singularity_measure": 0.8125, "failure": null,
                        "windows": [{"start": 0.0, "end": 10.0, "max_error_norm": 0.001234},
                                    {"start": 10.0, "end": 20.0, "max_error_norm": 0.000321}]},
                "CCT": {"max_error_norm": 0.0421, "max_error_x": 0.03, "max_error_y": 0.02,
                        "final_error_norm": 0.0421, "min_singularity_measure": 0.000731,
                        "failure": {"time": 4.0, "reason": "singularity <measure> below 1e-3"}},
                "LDMM": {"max_error_norm": 3.1e-14, "failure": null}
            },
            "cic": {"peak_displacement": 0.19996},
            "timing": {"integration_seconds": 0.0625, "total_seconds": 0.75}
        })
    }

    #[test]
    fn report_holds_scenario_table_and_every_figure() {
        let rec = synthetic_record();
        let dir = tempfile::tempdir().expect("tempdir");
        let figures = write_figures(&rec, dir.path()).expect("figures");
        let toml = "name = \"a & b\"\n[force]\nkind = \"<sin2>\"\n";
        write_report(&rec, &figures, &summary(), toml, dir.path()).expect("report");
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
        // LDMM has only some fields: the rest show as missing.
        let ldmm_row = html.split("<tr><td>LDMM</td>").nth(1).expect("LDMM row");
        let ldmm_row = ldmm_row.split("</tr>").next().expect("row end");
        assert!(ldmm_row.starts_with("<td>3.100e-14</td><td>–</td>"), "{ldmm_row}");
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
        write_report(&rec, &[], &json!({}), "", dir.path()).expect("report");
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
