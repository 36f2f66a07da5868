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
}

impl AppError {
    /// The process exit code: 2 for usage errors (a wrong flag value, an unknown link or
    /// joint, a URDF that cannot be used), 1 for everything else.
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
