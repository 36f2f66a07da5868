//! Writing outputs whole or not at all: every file is written to a temporary file in the
//! destination folder and renamed into place.

use crate::error::{AppError, AppResult};
use std::io::Write;
use std::path::Path;
use tempfile::NamedTempFile;

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
///
/// # Errors
/// [`AppError::Io`] naming `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> AppResult<()> {
    write_atomic_with(path, ".tmp", |tmp| {
        tmp.write_all(bytes).map_err(|source| AppError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Writes the file at `path` atomically: creates its folder, lets `fill` write a temporary
/// file named `.impmap-*<suffix>` in that folder (through its handle or its path; an encoder
/// that picks the format by extension wants the destination's `suffix`), syncs it and renames
/// it into place. On any error the temporary file is removed and `path` is left untouched.
///
/// # Errors
/// [`AppError::Io`] naming `path`, or the error of `fill`.
pub fn write_atomic_with(
    path: &Path,
    suffix: &str,
    fill: impl FnOnce(&mut NamedTempFile) -> AppResult<()>,
) -> AppResult<()> {
    let io = |source| AppError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(io)?;
    let mut tmp = tempfile::Builder::new()
        .prefix(".impmap-")
        .suffix(suffix)
        .tempfile_in(dir)
        .map_err(io)?;
    // Temporary files are created private (0600); outputs are ordinary files (0644).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(io)?;
    }
    fill(&mut tmp)?;
    tmp.as_file().sync_all().map_err(io)?;
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failing_fill_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        write_atomic(&path, b"old").unwrap();
        let r = write_atomic_with(&path, ".png", |tmp| {
            tmp.write_all(b"half").unwrap();
            Err(AppError::Usage("encoder failed".into()))
        });
        assert!(matches!(r, Err(AppError::Usage(_))));
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.png")]);
        // Through the path, as an encoder that picks its format by extension does.
        write_atomic_with(&path, ".png", |tmp| {
            assert!(tmp.path().extension().is_some_and(|e| e == "png"));
            std::fs::write(tmp.path(), b"new").map_err(|source| AppError::Io {
                path: tmp.path().to_path_buf(),
                source,
            })
        })
        .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
    }
}
