//! Errors of the application: every message names the file, line and key where one exists.

use std::path::PathBuf;

/// An application error.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// A scenario file is malformed or invalid.
    #[error("{file}:{line}: `{key}`: {message}")]
    Scenario {
        /// The scenario's path (or `<embedded>`).
        file: String,
        /// 1-based line of the offending key (0 when unknown).
        line: usize,
        /// Dotted key path, e.g. `gains.mass`.
        key: String,
        /// What is wrong and what would be valid.
        message: String,
    },
    /// A TOML file is not TOML: a syntax error outside any key the file names.
    #[error("{file}:{line}: TOML syntax: {message}")]
    Syntax {
        /// The file, as named in messages.
        file: String,
        /// 1-based line.
        line: usize,
        /// What the parser expected.
        message: String,
    },
    /// A CSV input (force log) is malformed.
    #[error("{file}:{line}: {message}")]
    Csv {
        /// The CSV's path.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Rendering a figure failed.
    #[error("figure `{name}`: {message}")]
    Plot {
        /// Figure name.
        name: String,
        /// The cause.
        message: String,
    },
    /// A URDF file is unreadable, malformed, or its chain is refused (file, line, element).
    #[error(transparent)]
    Urdf(impmap::robot::UrdfError),
    /// An error of the core library.
    #[error(transparent)]
    Core(#[from] impmap::Error),
    /// Invalid command-line usage.
    #[error("{0}")]
    Usage(String),
    /// An input file cannot be read as one: not a regular file, or larger than the input cap
    /// ([`crate::io::input::MAX_INPUT_BYTES`]).
    #[error("{0}")]
    Input(String),
    /// An output could not be written: the output folder is busy (another run holds its
    /// lock), or a folder is in the way of an output file.
    #[error("{0}")]
    Output(String),
}

impl AppError {
    /// The process exit code: 2 for usage errors (a wrong flag value, an unknown link or
    /// joint, a URDF that cannot be used), 1 for everything else: an input refused, or an
    /// output that could not be written ([`AppError::Output`], [`AppError::Io`]).
    #[must_use]
    pub fn exit_code(&self) -> u8 {
        match self {
            AppError::Usage(_) | AppError::Urdf(_) => 2,
            _ => 1,
        }
    }
}

/// Result alias of the application.
pub type AppResult<T> = Result<T, AppError>;

/// `text` with every number longer than 24 characters (Rust prints `1e-300` in full as a
/// 300-digit decimal) rewritten in its shortest round-trip form (`1e-300`): messages quote
/// user values, and a value must never turn into a wall of digits.
#[must_use]
pub fn tidy_numbers(text: &str) -> String {
    let is_num = |c: char| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E');
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit() || c == '-' || c == '.') {
        out.push_str(&rest[..start]);
        let tail = &rest[start..];
        let len = tail.find(|c: char| !is_num(c)).unwrap_or(tail.len());
        let token = &tail[..len];
        match token.parse::<f64>() {
            Ok(v) if token.len() > 24 => out.push_str(&format!("{v:?}")),
            _ => out.push_str(token),
        }
        rest = &tail[len..];
        if len == 0 {
            // A lone character that starts no number: keep it and move on.
            let c = rest.chars().next().map_or(0, char::len_utf8);
            out.push_str(&rest[..c]);
            rest = &rest[c..];
        }
    }
    out.push_str(rest);
    out
}

/// [`tidy_numbers`], and every decimal of 16 or more significant digits (`10.049999999999999`,
/// the sum or product of round values in binary) rounded to 12 of them (`10.05`): for text
/// that people read, such as `check`'s summary and `map`'s tables, never for data files.
#[must_use]
pub fn human_numbers(text: &str) -> String {
    let tidy = tidy_numbers(text);
    let is_num = |c: char| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E');
    let mut out = String::with_capacity(tidy.len());
    let mut rest = tidy.as_str();
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        // A number glued to a word (`ode3`, `q1`) is part of a name: keep it.
        let glued = rest[..start]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_alphanumeric() || c == '_');
        out.push_str(&rest[..start]);
        let tail = &rest[start..];
        let len = tail.find(|c: char| !is_num(c)).unwrap_or(tail.len());
        let token = tail[..len].trim_end_matches(['.', '-', '+', 'e', 'E']);
        let mantissa = token.split(['e', 'E']).next().unwrap_or("");
        let digits = mantissa
            .trim_start_matches(['0', '.'])
            .chars()
            .filter(char::is_ascii_digit)
            .count();
        match token.parse::<f64>() {
            Ok(v) if !glued && digits >= 16 && mantissa.contains('.') => {
                let r: f64 = format!("{v:.11e}").parse().unwrap_or(v);
                out.push_str(&format!("{r}"));
            }
            _ => out.push_str(token),
        }
        rest = &tail[token.len()..];
    }
    out.push_str(rest);
    out
}
