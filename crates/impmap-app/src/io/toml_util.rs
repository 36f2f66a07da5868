//! Reading scenario and experiment files: the spanned `Raw*` tables both formats share, the
//! [`Locator`] that turns a byte span of the TOML text, or the field path of a core error
//! ([`Locator::core_err`]), into a file/line/key error, and the checked readers of single
//! values (finite or positive numbers, pairs, gain matrices, solver and method names) that
//! every such error goes through.

// `!(x > t)` is deliberate: it is true for NaN, which must count as failing.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::error::{AppError, AppResult};
use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::robot::{PlanarArm, SerialChain};
use impmap::{CartesianGains, CartesianImpedance, Matrix, Vector};
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

/// Most integration steps a file may ask for: the solver steps of a simulation
/// (`end_time / step`), the plant steps of one experiment run (cycles × plant steps per
/// control period). Beyond this a run takes hours; files asking for more are rejected.
pub(crate) const MAX_STEPS: f64 = impmap::sim::MAX_STEPS as f64;

/// Most rows (output samples) of a `timeseries.csv`. The file is streamed (memory stays flat),
/// but each row of the planar arm is about 1.1 kB, more for a 7-joint chain: 1e6 rows are over
/// 1 GB of disk, so files asking for more are rejected with a pointer to `output_interval`.
pub(crate) const MAX_OUTPUT_ROWS: f64 = 1e6;

/// A spanned list that must hold two numbers (`[a, b]`).
pub(crate) type SPair = Spanned<Vec<Spanned<f64>>>;

/// Reads the input file at `path` and parses it with `parse(text, file label, its folder)`;
/// a parsed input without a `name` (`name_of` gives its slot) is named after the file's stem.
/// Shared by every file format, so each reads, labels and names its file alike.
///
/// # Errors
/// [`AppError::Io`] when the file cannot be read; [`AppError::Input`] when it is not a
/// regular file or is too large ([`crate::io::input::read_input`]); the errors of `parse`.
pub(crate) fn load_named<T>(
    path: &std::path::Path,
    parse: impl FnOnce(&str, &str, Option<&std::path::Path>) -> AppResult<T>,
    name_of: impl FnOnce(&mut T) -> &mut String,
) -> AppResult<T> {
    let text = crate::io::input::read_input_text(path)?;
    let mut v = parse(&text, &path.display().to_string(), path.parent())?;
    let name = name_of(&mut v);
    if name.is_empty() {
        *name = path
            .file_stem()
            .map_or_else(|| "scenario".into(), |n| n.to_string_lossy().into_owned());
    }
    Ok(v)
}

// ---------------------------------------------------------------------------------------------
// Locations

/// Turns byte spans of a scenario or experiment text into file/line/key error messages.
pub(crate) struct Locator<'a> {
    /// The TOML text.
    pub(crate) src: &'a str,
    /// The file label used in messages (a path, or `<embedded>/...`).
    pub(crate) file: &'a str,
}

impl Locator<'_> {
    /// 1-based line of byte offset `at`.
    pub(crate) fn line(&self, at: usize) -> usize {
        let at = at.min(self.src.len());
        self.src.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1
    }

    /// An error about the value at `span`, under the dotted `key`.
    pub(crate) fn err(&self, span: Range<usize>, key: &str, message: impl Into<String>) -> AppError {
        AppError::Scenario {
            file: self.file.to_string(),
            line: self.line(span.start),
            key: key.to_string(),
            message: crate::error::tidy_numbers(&message.into()),
        }
    }

    /// An error about a whole table (`[force]`): located at its header, else line 1.
    pub(crate) fn table_err(&self, table: &str, message: impl Into<String>) -> AppError {
        let line = Layout::of(self.src)
            .and_then(|l| l.header_start(table))
            .map_or(1, |at| self.line(at));
        AppError::Scenario {
            file: self.file.to_string(),
            line,
            key: table.to_string(),
            message: crate::error::tidy_numbers(&message.into()),
        }
    }

    /// A validation error of the core located at the key its [`impmap::FieldPath`] names: the
    /// one place that maps the core's paths to a file, line and key, for every file format.
    ///
    /// `at` says where the core's configuration sits in the file: `table` is the dotted key
    /// of the table whose keys are the configuration's fields (`controller`, `plant`, `""` for
    /// the top level), and `renames` lists the fields the file spells otherwise, as (core path
    /// prefix, file key relative to the top level) — `("sensor.rotation",
    /// "controller.sensor.rotation_deg")`. The path's remaining segments (indices included)
    /// follow the file key, so `limits.max_velocity[1]` under `controller` is
    /// `controller.limits.max_velocity[1]`, on the line of that array element. A key the file
    /// does not hold (a default) is reported on the line of its nearest enclosing key or
    /// table, and named as asked; a path deeper than the file's value (`gains.mass[1][1]` of
    /// a diagonal `mass = [a, b]`) is named by that value (`gains.mass[1]`). Errors without
    /// a path are reported at `table`'s header.
    pub(crate) fn core_err(&self, e: &impmap::Error, at: &CoreTable) -> AppError {
        let Some(path) = e.field() else {
            return self.table_err(at.table, e.to_string());
        };
        self.key_err(at.file_key(path), &core_message(e))
    }

    /// An error about the file's dotted `key` (with indices), located at that value, array
    /// element or table, else at its nearest enclosing one ([`Locator::core_err`], for a
    /// core path the caller translates itself).
    pub(crate) fn key_err(&self, mut key: String, message: &str) -> AppError {
        let mut line = 1;
        if let Some(layout) = Layout::of(self.src) {
            if let Some((start, found)) = layout.nearest(&key) {
                line = self.line(start);
                // A diagonal `[a, b]` holds `mass[1][1]` as `mass[1]`: name what the file has.
                if let Some(found) = found {
                    key = found.to_string();
                }
            }
        }
        AppError::Scenario {
            file: self.file.to_string(),
            line,
            key,
            message: crate::error::tidy_numbers(message),
        }
    }

    /// A TOML syntax or shape error (unknown key, wrong type, missing key), under the dotted
    /// key the parser's spans put its position in ([`Layout`]).
    pub(crate) fn toml_error(&self, e: &toml::de::Error) -> AppError {
        let message = e.message().trim().replace('\n', "; ");
        let layout = Layout::of(self.src);
        let (line, mut key) = match e.span() {
            Some(span) => (
                self.line(span.start),
                layout.as_ref().map_or_else(String::new, |l| l.key_at(span.start)),
            ),
            None => (1, String::new()),
        };
        // Name the offending key itself for unknown and missing fields.
        for prefix in ["unknown field `", "missing field `"] {
            if let Some(rest) = message.strip_prefix(prefix) {
                if let Some(field) = rest.split('`').next() {
                    let at = e.span().map_or(0, |s| s.start);
                    let header = (prefix == "unknown field `")
                        .then(|| layout.as_ref().and_then(|l| l.header_through(at, field)))
                        .flatten();
                    key = match header {
                        Some(header) => header,
                        None => {
                            let table = layout.as_ref().map_or_else(String::new, |l| l.table_at(at));
                            if table.is_empty() {
                                field.to_string()
                            } else {
                                format!("{table}.{field}")
                            }
                        }
                    };
                }
            }
        }
        if key.is_empty() {
            // A key written twice at the top level, or under a table: name it.
            if let Some(dup) = message
                .strip_prefix("duplicate key `")
                .and_then(|r| r.split('`').next())
            {
                key = match message
                    .split("in table `")
                    .nth(1)
                    .and_then(|r| r.split('`').next())
                {
                    Some(table) => format!("{table}.{dup}"),
                    None => dup.to_string(),
                };
            } else {
                // Not inside any key: a syntax error, located by its line only.
                return AppError::Syntax {
                    file: self.file.to_string(),
                    line,
                    message,
                };
            }
        }
        let message = match (message.starts_with("missing field `"), key.as_str()) {
            (true, "equilibrium.unit") => format!("{message}; expected \"deg\" or \"rad\""),
            _ => unknown_variant(&message, &key).unwrap_or(message),
        };
        AppError::Scenario {
            file: self.file.to_string(),
            line,
            key,
            message,
        }
    }
}

/// The message of a core error without the field its path names: the core's reason, and for
/// a gain what the matrix must be.
pub(crate) fn core_message(e: &impmap::Error) -> String {
    match e {
        impmap::Error::InvalidParameter { reason, .. } => reason.clone(),
        impmap::Error::InvalidGain { field, problem } => match gain_need(field) {
            Some(need) => format!("the matrix {problem}; {need}"),
            None => format!("the matrix {problem}"),
        },
        other => other.to_string(),
    }
}

/// What a Cartesian gain matrix must be, named by its path (`mass`, `damping[0][1]`, ...);
/// `None` for other matrices (the null-space gains).
fn gain_need(field: &impmap::FieldPath) -> Option<&'static str> {
    let field = field.without_indices();
    if field == "mass" {
        Some("M_x must be symmetric positive definite [kg]")
    } else if field == "damping" {
        Some("D_x must be symmetric positive semi-definite [N·s/m]")
    } else if field == "stiffness" {
        Some("K_x must be symmetric positive semi-definite [N/m]")
    } else {
        None
    }
}

/// Where a core configuration sits in a file, for [`Locator::core_err`]: the table holding
/// its fields and the fields the file names otherwise.
pub(crate) struct CoreTable<'a> {
    /// Dotted key of the table whose keys are the configuration's fields; `""` for the top
    /// level.
    pub(crate) table: &'a str,
    /// (core path prefix, file key from the top level) for fields the file spells otherwise;
    /// the first matching prefix wins.
    pub(crate) renames: &'a [(&'a str, &'a str)],
}

impl CoreTable<'_> {
    /// The configuration in `table`, with no renamed fields.
    pub(crate) const fn at(table: &str) -> CoreTable<'_> {
        CoreTable { table, renames: &[] }
    }

    /// The file's dotted key (with indices) of the core's `path`.
    pub(crate) fn file_key(&self, path: &impmap::FieldPath) -> String {
        let path = path.to_string();
        for (core, file) in self.renames {
            // A prefix at a segment boundary: `sensor.rotation` is one of
            // `sensor.rotation[0]` but not of `sensor.rotation_deg`.
            if let Some(rest) = path.strip_prefix(core) {
                if rest.is_empty() || rest.starts_with(['.', '[']) {
                    return format!("{file}{rest}");
                }
            }
        }
        join_key(self.table, &path)
    }
}

/// `a` then `b` as one dotted key (`b` may begin with an index).
fn join_key(a: &str, b: &str) -> String {
    match (a.is_empty(), b.is_empty()) {
        (true, _) => b.to_string(),
        (_, true) => a.to_string(),
        _ if b.starts_with('[') => format!("{a}{b}"),
        _ => format!("{a}.{b}"),
    }
}

/// Where the table headers and the key–value pairs of a TOML text are, from the parser's own
/// spans (`toml_edit`): what turns a byte offset of an error into the dotted key a user reads
/// (`force.segments[1].duration`), whatever the spacing, quoting, comments or multi-line
/// values of the file.
pub(crate) struct Layout {
    /// Headers (`[a.b]`, `[[a.b]]`), in file order.
    headers: Vec<Header>,
    /// Key–value pairs, in file order.
    entries: Vec<Entry>,
    /// The parts of values: array elements (`controller.limits.max_velocity[1]`, a matrix's
    /// `gains.mass[0][1]`) and the keys of inline tables, each with its own span.
    parts: Vec<Entry>,
}

struct Header {
    /// The header's line (from its `[` to the line's end).
    span: Range<usize>,
    /// The table's path with array indices (`force.segments[1]`).
    path: String,
    /// Its key names without indices (`["force", "segments"]`).
    names: Vec<String>,
}

struct Entry {
    /// From the key's first byte to the value's last.
    span: Range<usize>,
    /// The full dotted key (`simulation.step`, `force.segments[1].duration`).
    key: String,
}

impl Layout {
    /// The layout of `src`; `None` when it is not valid TOML (the parser's own error then
    /// says where).
    pub(crate) fn of(src: &str) -> Option<Self> {
        let doc = toml_edit::ImDocument::parse(src).ok()?;
        let mut layout = Layout {
            headers: Vec::new(),
            entries: Vec::new(),
            parts: Vec::new(),
        };
        layout.walk(doc.as_table(), "", &[]);
        // A table's span runs over its body; its header is the first line of it.
        for h in &mut layout.headers {
            let line_end = src[h.span.start..]
                .find('\n')
                .map_or(src.len(), |n| h.span.start + n);
            h.span = h.span.start..line_end;
        }
        layout.headers.sort_by_key(|h| h.span.start);
        layout.entries.sort_by_key(|e| e.span.start);
        Some(layout)
    }

    fn walk(&mut self, table: &toml_edit::Table, path: &str, names: &[String]) {
        let join = |k: &str| {
            if path.is_empty() {
                k.to_string()
            } else {
                format!("{path}.{k}")
            }
        };
        for (k, item) in table.iter() {
            let mut child_names = names.to_vec();
            child_names.push(k.to_string());
            match item {
                toml_edit::Item::Value(v) => {
                    let start = table.key(k).and_then(toml_edit::Key::span);
                    if let (Some(start), Some(end)) = (start, v.span()) {
                        self.entries.push(Entry {
                            span: start.start..end.end,
                            key: join(k),
                        });
                    }
                    self.walk_value(v, &join(k));
                }
                toml_edit::Item::Table(t) => {
                    let child = join(k);
                    if let Some(span) = t.span() {
                        self.headers.push(Header {
                            span,
                            path: child.clone(),
                            names: child_names.clone(),
                        });
                    }
                    self.walk(t, &child, &child_names);
                }
                toml_edit::Item::ArrayOfTables(a) => {
                    for (i, t) in a.iter().enumerate() {
                        let child = format!("{}[{i}]", join(k));
                        if let Some(span) = t.span() {
                            self.headers.push(Header {
                                span,
                                path: child.clone(),
                                names: child_names.clone(),
                            });
                        }
                        self.walk(t, &child, &child_names);
                    }
                }
                toml_edit::Item::None => {}
            }
        }
    }

    /// Records the parts of value `v` at `key`: array elements and inline-table keys, to any
    /// depth.
    fn walk_value(&mut self, v: &toml_edit::Value, key: &str) {
        match v {
            toml_edit::Value::Array(a) => {
                for (i, item) in a.iter().enumerate() {
                    let child = format!("{key}[{i}]");
                    if let Some(span) = item.span() {
                        self.parts.push(Entry {
                            span,
                            key: child.clone(),
                        });
                    }
                    self.walk_value(item, &child);
                }
            }
            toml_edit::Value::InlineTable(t) => {
                for (k, item) in t.iter() {
                    let child = format!("{key}.{k}");
                    let start = t.key(k).and_then(toml_edit::Key::span);
                    if let (Some(start), Some(end)) = (start, item.span()) {
                        self.parts.push(Entry {
                            span: start.start..end.end,
                            key: child.clone(),
                        });
                    }
                    self.walk_value(item, &child);
                }
            }
            _ => {}
        }
    }

    /// Where `key` (a dotted key with indices, as [`Locator::core_err`] builds it) is: the
    /// first byte of the value, array element or table it names, else of its nearest
    /// enclosing one in the file, with the key of that value when it is one (`None` for a
    /// table: a key the file leaves to its default is named as asked); `None` when the file
    /// holds none of them.
    pub(crate) fn nearest(&self, key: &str) -> Option<(usize, Option<&str>)> {
        let mut key = key;
        loop {
            let value = self.entries.iter().chain(&self.parts).find(|e| e.key == key);
            if let Some(e) = value {
                return Some((e.span.start, Some(e.key.as_str())));
            }
            if let Some(start) = self.header_start(key) {
                return Some((start, None));
            }
            // One segment up: `a.b[1]` → `a.b` → `a`.
            let cut = if key.ends_with(']') {
                key.rfind('[')
            } else {
                key.rfind(['.', '['])
            };
            key = &key[..cut?];
        }
    }

    /// The last header at or before byte `at`: the table whose body holds `at`.
    fn header_at(&self, at: usize) -> Option<&Header> {
        self.headers.iter().take_while(|h| h.span.start <= at).last()
    }

    /// The dotted path of the table in force at byte `at` (`force.segments[1]`), `""` at the
    /// top level; on a header, that header's table.
    pub(crate) fn table_at(&self, at: usize) -> String {
        self.header_at(at).map_or_else(String::new, |h| h.path.clone())
    }

    /// The dotted key of the value at byte `at`: the key–value pair that holds it, else the
    /// nearest one above it in the same table, else the table itself.
    pub(crate) fn key_at(&self, at: usize) -> String {
        let header = self.header_at(at);
        if let Some(h) = header.filter(|h| h.span.contains(&at)) {
            return h.path.clone();
        }
        let table_start = header.map_or(0, |h| h.span.end);
        let table = || header.map_or_else(String::new, |h| h.path.clone());
        self.entries
            .iter()
            .rfind(|e| e.span.start >= table_start && e.span.start <= at)
            .map_or_else(table, |e| e.key.clone())
    }

    /// For a header at byte `at` that names `field` (an unknown table, `[bogus]`,
    /// `[gains.extra]`, `[[bogus]]`): the header's dotted names through that field, which is
    /// the full key. `None` when `at` is on no header or the header has no such name.
    fn header_through(&self, at: usize, field: &str) -> Option<String> {
        let h = self.headers.iter().find(|h| h.span.contains(&at))?;
        let n = h.names.iter().rposition(|p| p == field)?;
        Some(h.names[..=n].join("."))
    }

    /// The first byte of the header of `table` (a path as [`Layout::table_at`] gives it).
    pub(crate) fn header_start(&self, table: &str) -> Option<usize> {
        self.headers
            .iter()
            .find(|h| h.path == table)
            .map(|h| h.span.start)
    }

    /// Each header's byte span and key names, in file order.
    pub(crate) fn headers(&self) -> impl Iterator<Item = (Range<usize>, &[String])> {
        self.headers.iter().map(|h| (h.span.clone(), h.names.as_slice()))
    }
}

// ---------------------------------------------------------------------------------------------
// Robots

/// Which robot a scenario names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotKind {
    /// The FUM SCARA's planar part: 2R, `l₁ = 0.4 m`, `l₂ = 0.3 m`.
    FumScara,
    /// A planar 2R arm with the scenario's `link_lengths`.
    Planar2R,
    /// A planar arm with the scenario's `link_lengths = [l1, …, lN]`; only `N = 2` can be
    /// simulated (`N = 1` is under-actuated for the 2-D tip task, `N > 2` redundant, which
    /// needs null-space gains).
    Planar,
}

impl RobotKind {
    /// The name used in scenario files (`"fum-scara"`, `"planar-2r"`, `"planar"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            RobotKind::FumScara => "fum-scara",
            RobotKind::Planar2R => "planar-2r",
            RobotKind::Planar => "planar",
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Checked values

/// A finite number.
pub(crate) fn finite(loc: &Locator, v: &Spanned<f64>, key: &str, what: &str) -> AppResult<f64> {
    let x = *v.get_ref();
    if x.is_finite() {
        Ok(x)
    } else {
        Err(loc.err(
            v.span(),
            key,
            format!("{x} is not a finite number; expected {what}"),
        ))
    }
}

/// A finite number `> 0`.
pub(crate) fn positive(loc: &Locator, v: &Spanned<f64>, key: &str, what: &str) -> AppResult<f64> {
    let x = finite(loc, v, key, what)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(loc.err(v.span(), key, format!("{x} is not > 0; expected {what}")))
    }
}

/// A finite number `≥ 0`.
pub(crate) fn non_negative(loc: &Locator, v: &Spanned<f64>, key: &str, what: &str) -> AppResult<f64> {
    let x = finite(loc, v, key, what)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(loc.err(v.span(), key, format!("{x} is negative; expected {what}")))
    }
}

/// Two finite numbers.
pub(crate) fn pair(loc: &Locator, v: &SPair, key: &str, what: &str) -> AppResult<[f64; 2]> {
    numbers(loc, v, key, what)
}

/// Exactly `K` finite numbers (`[a, b]`, `[x, y, z]`).
pub(crate) fn numbers<const K: usize>(
    loc: &Locator,
    v: &Spanned<Vec<Spanned<f64>>>,
    key: &str,
    what: &str,
) -> AppResult<[f64; K]> {
    let items = v.get_ref();
    if items.len() != K {
        return Err(loc.err(
            v.span(),
            key,
            format!("has {} entries; expected {K} ({what})", items.len()),
        ));
    }
    let mut out = [0.0; K];
    for (o, item) in out.iter_mut().zip(items) {
        *o = finite(loc, item, key, what)?;
    }
    Ok(out)
}

/// Exactly two numbers, unchecked: for values whose range the core validates (and names by
/// their path, see [`Locator::core_err`]).
pub(crate) fn two(loc: &Locator, v: &SPair, key: &str, what: &str) -> AppResult<[f64; 2]> {
    match v.get_ref().as_slice() {
        [a, b] => Ok([*a.get_ref(), *b.get_ref()]),
        items => Err(loc.err(
            v.span(),
            key,
            format!("has {} entries; expected 2 ({what})", items.len()),
        )),
    }
}

/// A check of one number: [`finite`], [`positive`] or [`non_negative`].
pub(crate) type Check = fn(&Locator, &Spanned<f64>, &str, &str) -> AppResult<f64>;

/// Two numbers, each passing `check` (`> 0` or `≥ 0`).
pub(crate) fn pair_with(
    loc: &Locator,
    v: &SPair,
    key: &str,
    what: &str,
    check: Check,
) -> AppResult<[f64; 2]> {
    pair(loc, v, key, what)?;
    let items = v.get_ref();
    Ok([
        check(loc, &items[0], key, what)?,
        check(loc, &items[1], key, what)?,
    ])
}

/// `[a, b]` as a vector.
pub(crate) fn vec2(a: [f64; 2]) -> Vector<2> {
    Vector::<2>::new(a[0], a[1])
}

/// The reason of a core error, without the field name the caller's key already gives.
pub(crate) fn core_reason(e: &impmap::Error) -> String {
    match e {
        impmap::Error::InvalidParameter { reason, .. } => reason.clone(),
        other => other.to_string(),
    }
}

/// serde's message for a name that is none of an enum's (`unknown variant `x`, expected one
/// of `a`, `b``) in the words of the other messages, with what each name means where the key
/// is one of the core's enums whose names are terse (`solver`); `None` for other messages.
fn unknown_variant(message: &str, key: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown variant `")?;
    let (given, expected) = rest.split_once("`, expected ")?;
    let names: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    let described: Vec<String> = match key.rsplit('.').next() {
        Some("solver") => Solver::ALL
            .iter()
            .map(|s| format!("\"{}\" ({})", s.name(), s.label()))
            .collect(),
        _ => names.iter().map(|n| format!("\"{n}\"")).collect(),
    };
    Some(format!(
        "unknown value `{given}`; valid values: {}",
        described.join(", ")
    ))
}

/// The joint methods listed at `key`, in file order (all of them when the key is absent),
/// each a [`Method`] read by its serde name (an unknown name is a located TOML error); a
/// method listed twice or an empty list is refused here. `reference` says in the message how
/// CIC takes part.
pub(crate) fn methods_listed(
    loc: &Locator,
    list: &Option<Spanned<Vec<Spanned<Method>>>>,
    key: &str,
    reference: &str,
) -> AppResult<Vec<Method>> {
    let Some(list) = list else {
        return Ok(Method::ALL.to_vec());
    };
    let mut out: Vec<Method> = Vec::new();
    for m in list.get_ref() {
        let method = *m.get_ref();
        if out.contains(&method) {
            return Err(loc.err(
                m.span(),
                key,
                format!(
                    "method `{}` is listed twice; list each method once",
                    method.name()
                ),
            ));
        }
        out.push(method);
    }
    if out.is_empty() {
        return Err(loc.err(
            list.span(),
            key,
            format!("is empty; list at least one of \"smm\", \"cct\", \"ldmm\" ({reference})"),
        ));
    }
    Ok(out)
}

/// The top-level `name`: trimmed, non-empty, no path separators (`example` shows one in the
/// message); `""` when absent.
pub(crate) fn file_name(loc: &Locator, name: &Option<Spanned<String>>, example: &str) -> AppResult<String> {
    let Some(n) = name else {
        return Ok(String::new());
    };
    let s = n.get_ref().trim();
    if s.is_empty() || s == "." || s == ".." || s.contains(['/', '\\']) {
        return Err(loc.err(
            n.span(),
            "name",
            format!("must be a non-empty name without path separators, e.g. \"{example}\""),
        ));
    }
    // The name becomes the default output folder: it must be a valid file name everywhere.
    if let Some(c) = s.chars().find(|c| c.is_control()) {
        return Err(loc.err(
            n.span(),
            "name",
            format!(
                "contains the control character {:?}; it names the output folder, so use letters, digits, '-', '_' or spaces, e.g. \"{example}\"",
                c
            ),
        ));
    }
    if s.len() > 255 {
        return Err(loc.err(
            n.span(),
            "name",
            format!(
                "is {} bytes long; it names the output folder, which most file systems limit to 255 bytes",
                s.len()
            ),
        ));
    }
    Ok(s.to_string())
}

// ---------------------------------------------------------------------------------------------
// Shared tables: [robot], [equilibrium], [gains]

/// `[robot]`: `kind` and, for `planar-2r` and `planar`, `link_lengths` [m].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRobot {
    pub(crate) kind: Spanned<String>,
    pub(crate) link_lengths: Option<SPair>,
}

/// The robot kind of `[robot]` and its link lengths `[l₁, l₂]` [m], each `> 0`.
pub(crate) fn robot(loc: &Locator, r: &RawRobot) -> AppResult<(RobotKind, [f64; 2])> {
    match (r.kind.get_ref().as_str(), &r.link_lengths) {
        ("fum-scara", None) => Ok((RobotKind::FumScara, [0.4, 0.3])),
        ("fum-scara", Some(l)) => Err(loc.err(
            l.span(),
            "robot.link_lengths",
            "the fum-scara has fixed link lengths (0.4 m, 0.3 m); remove this key or use kind = \"planar-2r\"",
        )),
        ("planar-2r", None) => Err(loc.err(
            r.kind.span(),
            "robot.link_lengths",
            "kind \"planar-2r\" needs link_lengths = [l1, l2] in metres, each > 0",
        )),
        ("planar-2r", Some(l)) => {
            let ls = pair_with(loc, l, "robot.link_lengths", "two link lengths [m], each > 0", positive)?;
            Ok((RobotKind::Planar2R, ls))
        }
        ("planar", None) => Err(loc.err(
            r.kind.span(),
            "robot.link_lengths",
            "kind \"planar\" needs link_lengths = [l1, …, lN] in metres, each > 0",
        )),
        ("planar", Some(l)) => {
            let n = l.get_ref().len();
            let reason = match n {
                2 => None,
                1 => Some("1 link is under-actuated for the 2-D tip task".to_string()),
                3..=7 => Some(format!(
                    "{n} links make the arm redundant for the 2-D tip task, which needs null-space gains the joint models do not offer yet"
                )),
                _ => Some(format!("{n} links; a planar arm has 1 to 7")),
            };
            if let Some(reason) = reason {
                return Err(loc.err(
                    l.span(),
                    "robot.link_lengths",
                    format!("{reason}; only 2 link lengths [l1, l2] (a planar 2R arm) can be simulated"),
                ));
            }
            let ls = pair_with(loc, l, "robot.link_lengths", "two link lengths [m], each > 0", positive)?;
            Ok((RobotKind::Planar, ls))
        }
        (other, _) => Err(loc.err(
            r.kind.span(),
            "robot.kind",
            format!("unknown robot `{other}`; valid kinds: \"fum-scara\" (planar 2R, l1 = 0.4 m, l2 = 0.3 m), \"planar-2r\" and \"planar\" (with link_lengths)"),
        )),
    }
}

/// `[equilibrium]`: the joint angles `joints` in `unit` (`"deg"` or `"rad"`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEquilibrium {
    pub(crate) unit: Spanned<String>,
    pub(crate) joints: SPair,
}

/// The equilibrium pose `θ₀` [rad] of `[equilibrium]`; its singularity measure must lie above
/// `threshold`.
pub(crate) fn equilibrium(
    loc: &Locator,
    e: &RawEquilibrium,
    robot: &PlanarArm<2>,
    threshold: f64,
) -> AppResult<Vector<2>> {
    let scale = match e.unit.get_ref().as_str() {
        "deg" => std::f64::consts::PI / 180.0,
        "rad" => 1.0,
        other => {
            return Err(loc.err(
                e.unit.span(),
                "equilibrium.unit",
                format!("unknown unit `{other}`; valid units: \"deg\", \"rad\""),
            ))
        }
    };
    let q = pair(loc, &e.joints, "equilibrium.joints", "two joint angles")?;
    let q = Vector::<2>::new(q[0] * scale, q[1] * scale);
    let measure = robot.singularity_measure(&robot.jacobian(&q));
    if !(measure > threshold) {
        return Err(loc.err(
            e.joints.span(),
            "equilibrium.joints",
            format!(
                "the pose is singular: its singularity measure |sin θ2| = {measure:.3e} is at or below the threshold {threshold:.3e}; choose θ2 away from 0° and ±180°"
            ),
        ));
    }
    Ok(q)
}

/// `[gains]`: `M_x`, `D_x`, `K_x`, each a diagonal or a full 2×2 matrix.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGains {
    pub(crate) mass: Spanned<toml::Value>,
    pub(crate) damping: Spanned<toml::Value>,
    pub(crate) stiffness: Spanned<toml::Value>,
}

/// Reads a gain given as a diagonal `[a, b]` or a full matrix `[[a, b], [c, d]]`.
pub(crate) fn gain_matrix(loc: &Locator, v: &Spanned<toml::Value>, key: &str) -> AppResult<Matrix<2, 2>> {
    let shape_msg = "expected a diagonal [a, b] or a full 2×2 matrix [[a11, a12], [a21, a22]] of numbers";
    let num = |x: &toml::Value| -> Option<f64> {
        match x {
            toml::Value::Integer(i) => Some(*i as f64),
            toml::Value::Float(f) => Some(*f),
            _ => None,
        }
    };
    let toml::Value::Array(items) = v.get_ref() else {
        return Err(loc.err(v.span(), key, shape_msg));
    };
    let m = if items.len() == 2 && items.iter().all(|x| num(x).is_some()) {
        let d: Vec<f64> = items.iter().filter_map(num).collect();
        Matrix::<2, 2>::new(d[0], 0.0, 0.0, d[1])
    } else if items.len() == 2
        && items
            .iter()
            .all(|r| matches!(r, toml::Value::Array(row) if row.len() == 2 && row.iter().all(|x| num(x).is_some())))
    {
        let e: Vec<f64> = items
            .iter()
            .filter_map(|r| r.as_array())
            .flat_map(|row| row.iter().filter_map(num))
            .collect();
        Matrix::<2, 2>::new(e[0], e[1], e[2], e[3])
    } else {
        return Err(loc.err(v.span(), key, shape_msg));
    };
    // Finiteness and definiteness are the core's (`CartesianGains::new`), located by the
    // element's path.
    Ok(m)
}

/// The validated Cartesian gains of `[gains]`.
pub(crate) fn gains(loc: &Locator, g: &RawGains) -> AppResult<CartesianGains<2>> {
    let imp = CartesianImpedance {
        mass: gain_matrix(loc, &g.mass, "gains.mass")?,
        damping: gain_matrix(loc, &g.damping, "gains.damping")?,
        stiffness: gain_matrix(loc, &g.stiffness, "gains.stiffness")?,
    };
    CartesianGains::new(imp).map_err(|e| loc.core_err(&e, &CoreTable::at("gains")))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"name = "x"   # top level
[ simulation ]
step = 1e-4
methods = [
  "smm",
  "ldmm",   # a comment with [brackets] = 3
]
note = """
[not.a.header]
fake = 1
"""
"quoted key" = 2
gains.mass = 1.0

[[force.segments]]
duration = 1.0

[[force.segments]]
start = 0.5
duration = 2.0
"#;

    fn at(needle: &str) -> usize {
        TEXT.find(needle)
            .unwrap_or_else(|| panic!("{needle} not in the text"))
    }

    #[test]
    fn keys_follow_the_parser_not_the_lines() {
        let l = Layout::of(TEXT).unwrap();
        assert_eq!(l.key_at(at("\"x\"")), "name");
        assert_eq!(l.key_at(at("1e-4")), "simulation.step");
        // Inside a multi-line array, on the line of a later element, past a comment.
        assert_eq!(l.key_at(at("\"ldmm\"")), "simulation.methods");
        // A multi-line string holding what looks like a header and a key is one value.
        assert_eq!(l.key_at(at("fake = 1")), "simulation.note");
        assert_eq!(l.table_at(at("fake = 1")), "simulation");
        assert_eq!(l.key_at(at("= 2")), "simulation.quoted key");
        assert_eq!(l.key_at(at("1.0\n\n")), "simulation.gains.mass");
        // Arrays of tables are counted.
        assert_eq!(l.key_at(at("duration = 1.0")), "force.segments[0].duration");
        assert_eq!(l.key_at(at("2.0")), "force.segments[1].duration");
        assert_eq!(l.table_at(at("start = 0.5")), "force.segments[1]");
        // On a header: the header's table; a spaced header is found by its name.
        assert_eq!(l.key_at(at("[ simulation ]") + 3), "simulation");
        assert_eq!(l.header_start("simulation"), Some(at("[ simulation ]")));
        assert_eq!(
            l.header_start("force.segments[1]"),
            Some(at("[[force.segments]]\nstart"))
        );
        assert_eq!(l.header_start("nowhere"), None);
    }

    #[test]
    fn an_unknown_table_is_named_through_its_field() {
        let text = "[gains]\nmass = 1\n[gains.extra.deep]\nx = 1\n";
        let l = Layout::of(text).unwrap();
        let h = text.find("[gains.extra").unwrap();
        assert_eq!(l.header_through(h + 1, "extra").as_deref(), Some("gains.extra"));
        assert_eq!(l.header_through(h + 1, "gains").as_deref(), Some("gains"));
        assert_eq!(l.header_through(h + 1, "other"), None);
        assert_eq!(l.header_through(text.find("x = 1").unwrap(), "extra"), None);
    }

    /// The file line, key and message of core error `e` in `text` under `at`.
    fn located(text: &str, e: &impmap::Error, at: &CoreTable) -> (usize, String, String) {
        let loc = Locator {
            src: text,
            file: "f.toml",
        };
        match loc.core_err(e, at) {
            AppError::Scenario {
                file,
                line,
                key,
                message,
            } => {
                assert_eq!(file, "f.toml");
                (line, key, message)
            }
            other => panic!("{other:?}"),
        }
    }

    const CONTROLLER: CoreTable = CoreTable {
        table: "controller",
        renames: &[("sensor.rotation", "controller.sensor.rotation_deg")],
    };

    #[test]
    fn a_nested_sensor_field_is_located_at_its_key() {
        // The sensor names `cutoff_hz`; the controller that validates it puts `sensor.` in
        // front; the file holds it in `[controller.sensor]`.
        let sensor = impmap::control::SensorConfig::<2> {
            cutoff_hz: Some(-5.0),
            ..Default::default()
        };
        let e = sensor.validate().unwrap_err().within("sensor");
        assert_eq!(e.field().unwrap(), &"sensor.cutoff_hz");
        let text = "[controller]\nsubsteps = 1\n\n[controller.sensor]\nbias = [0, 0]\ncutoff_hz = -5.0\n";
        let (line, key, message) = located(text, &e, &CONTROLLER);
        assert_eq!((line, key.as_str()), (6, "controller.sensor.cutoff_hz"));
        assert!(message.contains("not a finite frequency > 0"), "{message}");
        // The same key in an inline table, and a renamed key (the file gives an angle).
        let text = "[controller]\nsubsteps = 1\nsensor = { bias = [0, 0], cutoff_hz = -5.0 }\n";
        assert_eq!(located(text, &e, &CONTROLLER).0, 3);
        let rot = impmap::Error::InvalidParameter {
            field: "sensor.rotation".into(),
            reason: "r".into(),
        };
        let text = "[controller.sensor]\ncutoff_hz = 5\nrotation_deg = 3\n";
        let (line, key, _) = located(text, &rot, &CONTROLLER);
        assert_eq!((line, key.as_str()), (3, "controller.sensor.rotation_deg"));
        // A key the file leaves to its default: named as asked, at its table's header.
        let text = "name = \"x\"\n\n[controller.sensor]\nbias = [0, 0]\n";
        let (line, key, _) = located(text, &e, &CONTROLLER);
        assert_eq!((line, key.as_str()), (3, "controller.sensor.cutoff_hz"));
    }

    #[test]
    fn an_indexed_limit_is_located_at_its_element() {
        let limits = impmap::control::Limits::<2> {
            max_velocity: Some(Vector::<2>::new(3.0, -1.0)),
            ..Default::default()
        };
        let e = impmap::control::Limiter::new(limits)
            .unwrap_err()
            .within("limits");
        assert_eq!(e.field().unwrap(), &"limits.max_velocity[1]");
        // A multi-line array: the line of the element itself.
        let text = "[controller.limits]\nmax_velocity = [\n  3.0,\n  -1.0,\n]\n";
        let (line, key, message) = located(text, &e, &CONTROLLER);
        assert_eq!((line, key.as_str()), (4, "controller.limits.max_velocity[1]"));
        assert!(message.contains("joint 2 has limit -1"), "{message}");
    }

    #[test]
    fn a_gain_matrix_element_is_located_at_its_row() {
        let mut imp = CartesianImpedance::<2>::diagonal([10.0; 2], [100.0; 2], [100.0; 2]);
        imp.mass[(1, 0)] = f64::NAN;
        let e = CartesianGains::new(imp).unwrap_err();
        assert_eq!(e.field().unwrap(), &"mass[1][0]");
        let text = "[gains]\nmass = [\n  [10.0, 0.0],\n  [nan, 10.0],\n]\ndamping = [100, 100]\n";
        let (line, key, message) = located(text, &e, &CoreTable::at("gains"));
        assert_eq!((line, key.as_str()), (4, "gains.mass[1][0]"));
        assert!(message.contains("non-finite element"), "{message}");
        assert!(
            message.contains("M_x must be symmetric positive definite"),
            "{message}"
        );
        // A diagonal `[a, b]` holds element (1, 1) as its second entry: named as the file has it.
        let mut imp = CartesianImpedance::<2>::diagonal([10.0; 2], [100.0; 2], [100.0; 2]);
        imp.stiffness[(1, 1)] = f64::INFINITY;
        let e = CartesianGains::new(imp).unwrap_err();
        let text = "[gains]\nmass = [10, 10]\nstiffness = [\n  100,\n  inf,\n]\n";
        let (line, key, _) = located(text, &e, &CoreTable::at("gains"));
        assert_eq!((line, key.as_str()), (5, "gains.stiffness[1]"));
    }

    #[test]
    fn invalid_toml_has_no_layout() {
        assert!(Layout::of("[a\nb = ").is_none());
    }

    #[test]
    fn a_type_error_is_located_at_its_key() {
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Sim {
            step: f64,
            methods: Vec<Method>,
        }
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Doc {
            simulation: Sim,
        }
        let text = "[simulation]\nstep = 1e-4\nmethods = [\n  \"smm\",\n  \"lddm\",\n]\n";
        let e = toml::from_str::<Doc>(text).unwrap_err();
        let loc = Locator {
            src: text,
            file: "f.toml",
        };
        match loc.toml_error(&e) {
            AppError::Scenario {
                line, key, message, ..
            } => {
                assert_eq!(line, 5);
                assert_eq!(key, "simulation.methods");
                assert_eq!(
                    message,
                    "unknown value `lddm`; valid values: \"smm\", \"cct\", \"ldmm\""
                );
            }
            other => panic!("{other:?}"),
        }
    }
}
