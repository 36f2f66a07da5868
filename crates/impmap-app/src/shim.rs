//! Stand-ins for the figure and report writers while `plots.rs` and `report.rs` are being
//! written; same signatures, no output.

/// Figures (stand-in).
pub mod plots {
    use crate::error::AppResult;
    use crate::record::RunRecord;
    use std::path::{Path, PathBuf};

    /// One written figure.
    #[derive(Debug, Clone)]
    pub struct Figure {
        /// Short file-stem name.
        pub name: String,
        /// Human title.
        pub title: String,
        /// The SVG file.
        pub svg: PathBuf,
        /// The PNG file.
        pub png: PathBuf,
    }

    /// Writes no figures.
    ///
    /// # Errors
    /// Never.
    pub fn write_figures(_rec: &RunRecord, _dir: &Path) -> AppResult<Vec<Figure>> {
        Ok(Vec::new())
    }
}

/// Report (stand-in).
pub mod report {
    use super::plots::Figure;
    use crate::error::AppResult;
    use crate::record::RunRecord;
    use std::path::Path;

    /// Writes no report.
    ///
    /// # Errors
    /// Never.
    pub fn write_report(
        _rec: &RunRecord,
        _figures: &[Figure],
        _summary: &serde_json::Value,
        _scenario_toml: &str,
        _dir: &Path,
    ) -> AppResult<()> {
        Ok(())
    }
}
