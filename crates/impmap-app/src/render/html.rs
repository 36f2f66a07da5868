//! The HTML half of every report: the page's frame and style sheet, the provenance line, the
//! figure navigation and inlined SVGs, and the number and text formats the pages share. Each
//! pipeline's `report` module writes its own page with these.

use crate::error::{AppError, AppResult};
use crate::io::provenance::Provenance;
use crate::record::RunRecord;
use crate::render::figure::Figure;
use std::fmt::Write as _;

/// File name of the report inside the output folder.
pub const REPORT_FILE: &str = "report.html";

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

/// What a reference that left the robot's reachable workspace at `t` [s] means, for a report.
pub(crate) fn left_workspace_text(t: f64) -> String {
    format!(
        "left the robot's reachable workspace at t = {t:.4} s: no joint configuration can follow it from then on"
    )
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
