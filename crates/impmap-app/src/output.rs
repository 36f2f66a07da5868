//! Writing outputs whole or not at all.
//!
//! - One file: [`write_atomic`] writes a temporary file in the destination folder and renames
//!   it into place.
//! - A command's set of files: [`Staged`] renders them all into a fresh staging folder, and
//!   only once every file is there moves them into the output folder, so a failure part-way
//!   leaves that folder's contents exactly as they were. Files of the folder that the command
//!   does not write (other runs' outputs, the user's own files) are kept.

use crate::error::{AppError, AppResult};
use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};
use tempfile::{NamedTempFile, TempDir};

/// Prefix of the staging folders [`Staged`] creates (and removes) beside an output folder.
pub const STAGING_PREFIX: &str = ".impmap-staging-";

/// File that [`Staged::commit`] moves last: every command writes it, and its presence in an
/// output folder marks a complete set.
pub const LAST_FILE: &str = "summary.json";

/// The outputs of one command, staged before they reach their folder.
///
/// `Staged::new(target)` creates an empty staging folder `.impmap-staging-*` inside `target`
/// when it exists, else beside it (so always on `target`'s file system); the command renders every output into [`Staged::dir`]; then
/// [`Staged::commit`] creates `target` if needed and renames each staged file into it,
/// replacing files of the same name and leaving every other entry of `target` alone. Dropping
/// a `Staged` without committing (any error before the move) removes the staging folder and
/// leaves `target` untouched.
#[derive(Debug)]
pub struct Staged {
    target: PathBuf,
    staging: TempDir,
}

/// Checks that `target` can be an output folder: absent, or an existing folder.
///
/// # Errors
/// [`AppError::Usage`] naming `target` when it exists and is not a folder.
pub fn check_target(target: &Path) -> AppResult<()> {
    match std::fs::metadata(target) {
        Ok(m) if !m.is_dir() => Err(AppError::Usage(format!(
            "{}: is a file, not a folder; give --out a folder for the outputs",
            target.display()
        ))),
        _ => Ok(()),
    }
}

/// The canonical form of `path`: itself when it exists, else its canonical parent joined with
/// its name (an output that does not exist yet), else `path` as given.
fn canonical(path: &Path) -> PathBuf {
    if let Ok(c) = path.canonicalize() {
        return c;
    }
    match (path.parent(), path.file_name()) {
        (Some(parent), Some(name)) => {
            let parent = if parent.as_os_str().is_empty() {
                Path::new(".")
            } else {
                parent
            };
            parent
                .canonicalize()
                .map_or_else(|_| path.to_path_buf(), |p| p.join(name))
        }
        _ => path.to_path_buf(),
    }
}

/// Whether a file called `name` may be among a command's outputs: one of `outputs`, or a
/// figure (`.svg`, `.png`) or report (`.html`), whose names depend on the run.
fn may_be_output(name: &std::ffi::OsStr, outputs: &[&str]) -> bool {
    let name = name.to_string_lossy();
    outputs.iter().any(|o| *o == name)
        || [".svg", ".png", ".html"]
            .iter()
            .any(|ext| name.to_ascii_lowercase().ends_with(ext))
}

/// Refuses a run whose outputs in `out` would replace one of its `inputs` (the scenario, a
/// force log, a recorded log): compared as canonical paths, so a symlink or `./` counts too.
/// `outputs` names the command's fixed output files; figures and the report are covered by
/// their extensions. Call it before the run, so nothing is computed in vain.
///
/// # Errors
/// [`AppError::Usage`] naming the input and the output that would replace it.
pub fn refuse_overwriting_inputs(out: &Path, outputs: &[&str], inputs: &[&Path]) -> AppResult<()> {
    let out_dir = canonical(out);
    for input in inputs {
        let Ok(real) = input.canonicalize() else { continue };
        // The input as named (its folder resolved) and the file it points to, if a symlink:
        // either inside the output folder under an output's name is replaced by the run.
        let named = match (input.parent(), input.file_name()) {
            (Some(p), Some(n)) => canonical(if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            })
            .join(n),
            _ => real.clone(),
        };
        for candidate in [&named, &real] {
            let (Some(parent), Some(name)) = (candidate.parent(), candidate.file_name()) else {
                continue;
            };
            if parent == out_dir && may_be_output(name, outputs) {
                return Err(AppError::Usage(format!(
                    "{}: this input would be replaced by the output {}; choose another --out folder or move the input",
                    input.display(),
                    out.join(name).display()
                )));
            }
        }
    }
    Ok(())
}

impl Staged {
    /// Creates the staging folder for the output folder `target`: inside `target` when it
    /// already exists (so the final renames never cross a file system, even when `target` is a
    /// mount point), else in `target`'s parent (created if missing), where the new `target`
    /// will be created too. The staging folder is removed when `self` is dropped.
    ///
    /// # Errors
    /// As [`check_target`]; [`AppError::Io`] naming the folder that cannot hold the staging
    /// folder.
    pub fn new(target: &Path) -> AppResult<Self> {
        check_target(target)?;
        let home = if target.is_dir() {
            target.to_path_buf()
        } else {
            match target.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            }
        };
        let staging = std::fs::create_dir_all(&home)
            .and_then(|()| tempfile::Builder::new().prefix(STAGING_PREFIX).tempdir_in(&home))
            .map_err(|source| AppError::Io { path: home, source })?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
        })
    }

    /// The staging folder: write every output of the command here.
    #[must_use]
    pub fn dir(&self) -> &Path {
        self.staging.path()
    }

    /// Moves every staged file into the output folder (created if needed), in name order with
    /// [`LAST_FILE`] last, then removes the staging folder.
    ///
    /// Before anything is created or moved, every destination is checked: an existing folder
    /// where a staged file should go is an error, and the output folder is left untouched.
    ///
    /// # Errors
    /// [`AppError::Usage`] naming a destination that is a folder, or the output folder when it
    /// has become a file ([`check_target`]); [`AppError::Io`] naming the
    /// file when listing, creating or renaming fails (a rename failing after earlier ones,
    /// which the checks above make unlikely, leaves the files moved so far).
    pub fn commit(self) -> AppResult<()> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| AppError::Io { path, source }
        };
        let mut names: Vec<OsString> = std::fs::read_dir(self.dir())
            .map_err(io(self.dir()))?
            .map(|e| e.map(|e| e.file_name()))
            .collect::<std::io::Result<_>>()
            .map_err(io(self.dir()))?;
        names.sort_by_key(|n| (n.as_os_str() == LAST_FILE, n.clone()));
        check_target(&self.target)?;
        for name in &names {
            let dest = self.target.join(name);
            if std::fs::symlink_metadata(&dest).is_ok_and(|m| m.is_dir()) {
                return Err(AppError::Usage(format!(
                    "{}: is a folder, so the output file of that name cannot replace it; nothing was written to {}",
                    dest.display(),
                    self.target.display()
                )));
            }
        }
        std::fs::create_dir_all(&self.target).map_err(io(&self.target))?;
        for name in &names {
            let dest = self.target.join(name);
            std::fs::rename(self.dir().join(name), &dest).map_err(io(&dest))?;
        }
        Ok(())
    }
}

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

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// An existing output folder holds its own staging folder, so the final renames stay on
    /// its file system (it may be a mount point); a new one is staged beside it.
    #[test]
    fn staging_lives_on_the_targets_file_system() {
        let root = tempfile::tempdir().unwrap();
        let existing = root.path().join("existing");
        std::fs::create_dir(&existing).unwrap();
        let staged = Staged::new(&existing).unwrap();
        assert_eq!(staged.dir().parent(), Some(existing.as_path()));
        std::fs::write(staged.dir().join(LAST_FILE), "{}").unwrap();
        staged.commit().unwrap();
        assert_eq!(names(&existing), vec![LAST_FILE.to_string()]);

        let fresh = root.path().join("fresh");
        let staged = Staged::new(&fresh).unwrap();
        assert_eq!(staged.dir().parent(), Some(root.path()));
        drop(staged);
        assert_eq!(names(root.path()), vec!["existing".to_string()]);
    }

    #[test]
    fn an_uncommitted_set_creates_nothing_and_leaves_no_staging() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("sub").join("out");
        let staged = Staged::new(&target).unwrap();
        write_atomic(&staged.dir().join("a.csv"), b"a").unwrap();
        assert!(staged.dir().starts_with(root.path().join("sub")));
        drop(staged);
        assert!(!target.exists());
        assert!(names(&root.path().join("sub")).is_empty());
    }

    #[test]
    fn commit_replaces_its_own_files_and_keeps_the_others() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("notes.txt"), b"mine").unwrap();
        std::fs::write(target.join("a.csv"), b"old").unwrap();
        let staged = Staged::new(&target).unwrap();
        write_atomic(&staged.dir().join("a.csv"), b"new").unwrap();
        write_atomic(&staged.dir().join(LAST_FILE), b"{}").unwrap();
        staged.commit().unwrap();
        assert_eq!(names(&target), ["a.csv", "notes.txt", LAST_FILE]);
        assert_eq!(std::fs::read(target.join("a.csv")).unwrap(), b"new");
        assert_eq!(std::fs::read(target.join("notes.txt")).unwrap(), b"mine");
        assert_eq!(names(root.path()), ["out"]);
    }

    #[test]
    fn a_folder_in_the_way_fails_the_commit_before_anything_moves() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        std::fs::create_dir_all(target.join("b.png")).unwrap();
        let staged = Staged::new(&target).unwrap();
        for f in ["a.csv", "b.png", "c.svg"] {
            write_atomic(&staged.dir().join(f), b"x").unwrap();
        }
        let e = staged.commit().unwrap_err();
        assert!(
            matches!(&e, AppError::Usage(m) if m.contains("b.png") && m.contains("is a folder")),
            "{e}"
        );
        assert_eq!(names(&target), ["b.png"]);
        assert!(names(&target.join("b.png")).is_empty());
        assert_eq!(names(root.path()), ["out"]);
    }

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
