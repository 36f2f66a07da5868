//! Writing outputs whole or not at all, and output folders a user can trust.
//!
//! - One file: [`write_atomic`] writes a temporary file in the destination folder and renames
//!   it into place.
//! - A command's set of files: [`Staged`] renders them all into a fresh staging folder, and
//!   only once every file is there moves them into the output folder, so a failure part-way
//!   leaves that folder's contents exactly as they were. Files of the folder that the command
//!   does not write (other runs' outputs, the user's own files) are kept.
//! - The manifest: [`MANIFEST_FILE`] lists every output with its size and SHA-256 and is
//!   written last, so a folder whose manifest is missing, or does not match its files, is
//!   incomplete. A run removes the earlier outputs that the previous manifest lists, that it
//!   does not produce again and that are unchanged since; it never touches a file no manifest
//!   lists, nor one a manifest names by anything but a plain file name of a regular file in
//!   the folder (a path such as `../x` or `/x`, a symlink).
//! - One writer at a time: [`Staged::new`] creates the output folder if needed and takes an
//!   advisory lock on [`LOCK_FILE`] inside it: one lock per folder, whatever existed before,
//!   and the same file whichever path (a symlink, `./`) names the folder. A second run on the
//!   same folder fails at once, saying so. A folder the run created and leaves empty (it
//!   failed) is removed again.
//! - Inputs are safe: every file a run reads is registered ([`protect_input`]); a commit
//!   neither replaces nor removes one, paths compared canonically.
//! - No folder that holds far more than outputs: `/`, the home folder and the folders that
//!   contain the current one are refused as output folders ([`check_target`]).
//! - No debris: staging folders carry their process id; SIGINT and SIGTERM remove the
//!   process's own ([`install_signal_cleanup`]), and the next run removes those of processes
//!   that no longer exist.

use crate::error::{AppError, AppResult};
use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use tempfile::{NamedTempFile, TempDir};

/// Prefix of the staging folders [`Staged`] creates (and removes) beside an output folder,
/// followed by the process id and a random part (`.impmap-staging-1234-Ab3xYz`).
pub const STAGING_PREFIX: &str = ".impmap-staging-";

/// File of the command's outputs that [`Staged::commit`] moves last (before the manifest):
/// every command writes it.
pub const LAST_FILE: &str = "summary.json";

/// The manifest of an output folder, written after every output is in place.
pub const MANIFEST_FILE: &str = "manifest.json";

/// The lock file of an output folder, inside it: one per folder, whatever the path that
/// names the folder.
pub const LOCK_FILE: &str = ".impmap-lock";

/// What an interrupted run of this process leaves, for [`install_signal_cleanup`].
#[derive(Debug, Clone, PartialEq, Eq)]
enum Debris {
    /// A staging folder, removed with its contents.
    Staging(PathBuf),
    /// A lock file.
    Lock(PathBuf),
    /// An output folder the run created, removed only when empty.
    Created(PathBuf),
}

/// Staging folders, lock files and created folders of this process, in the order they are
/// to be removed on a signal.
static ACTIVE_STAGING: std::sync::Mutex<Vec<Debris>> = std::sync::Mutex::new(Vec::new());

/// Files this process read as inputs, each in its canonical forms ([`input_forms`]).
static INPUTS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// The path `path` as named (its folder resolved, the last component kept, so a symlink is
/// itself) and the file it resolves to, when they can be told.
fn input_forms(path: &Path) -> Vec<PathBuf> {
    let mut forms = Vec::with_capacity(2);
    if let (Some(parent), Some(name)) = (path.parent(), path.file_name()) {
        let parent = if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        };
        if let Ok(p) = parent.canonicalize() {
            forms.push(p.join(name));
        }
    }
    if let Ok(real) = path.canonicalize() {
        if !forms.contains(&real) {
            forms.push(real);
        }
    }
    forms
}

/// Registers `path` as an input of this run, so that no commit of this process replaces or
/// removes it (as named, or the file it resolves to). The readers of every input call it.
pub fn protect_input(path: &Path) {
    let forms = input_forms(path);
    if let Ok(mut inputs) = INPUTS.lock() {
        for f in forms {
            if !inputs.contains(&f) {
                inputs.push(f);
            }
        }
    }
}

/// Whether `path` (as named, or what it resolves to) is an input of this run.
fn is_input(path: &Path) -> bool {
    let forms = input_forms(path);
    INPUTS
        .lock()
        .is_ok_and(|inputs| forms.iter().any(|f| inputs.contains(f)))
}

/// Removes this process's staging folders and lock files on SIGINT (Ctrl-C) and SIGTERM,
/// then exits with code 130, so an interrupted run leaves its output folder as it was. Call
/// once, at start.
pub fn install_signal_cleanup() {
    // A second installation (a library user's own handler) is not an error worth failing on.
    let _ = ctrlc::set_handler(|| {
        if COOPERATIVE.load(Ordering::SeqCst) && !INTERRUPTED.swap(true, Ordering::SeqCst) {
            eprintln!("interrupted: finishing the work in progress and keeping what is done (Ctrl-C again stops at once, keeping nothing)");
            return;
        }
        if let Ok(debris) = ACTIVE_STAGING.lock() {
            for d in debris.iter() {
                let _ = match d {
                    Debris::Staging(p) => std::fs::remove_dir_all(p),
                    Debris::Lock(p) => std::fs::remove_file(p),
                    Debris::Created(p) => std::fs::remove_dir(p),
                };
            }
        }
        eprintln!(
            "interrupted: the outputs in progress were not written (files already complete, such as a sweep's kept partial results, are left as they are)"
        );
        std::process::exit(130);
    });
}

/// Set while a command handles interruption itself ([`CooperativeInterrupt`]).
static COOPERATIVE: AtomicBool = AtomicBool::new(false);
/// Set by the first SIGINT/SIGTERM while [`COOPERATIVE`] is set.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// While alive, the first SIGINT or SIGTERM does not end the process: it only sets
/// [`CooperativeInterrupt::flag`], so a long command (a sweep) can finish the work in
/// progress, keep what is done and return; a second signal ends the process as usual
/// ([`install_signal_cleanup`]).
#[derive(Debug)]
pub struct CooperativeInterrupt(());

impl CooperativeInterrupt {
    /// Starts handling interruption cooperatively.
    #[must_use]
    pub fn new() -> Self {
        INTERRUPTED.store(false, Ordering::SeqCst);
        COOPERATIVE.store(true, Ordering::SeqCst);
        Self(())
    }

    /// The flag the first signal sets (`true` once interrupted).
    #[must_use]
    pub fn flag(&self) -> &'static AtomicBool {
        &INTERRUPTED
    }

    /// Whether a signal arrived.
    #[must_use]
    pub fn interrupted(&self) -> bool {
        INTERRUPTED.load(Ordering::SeqCst)
    }
}

impl Default for CooperativeInterrupt {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for CooperativeInterrupt {
    fn drop(&mut self) {
        COOPERATIVE.store(false, Ordering::SeqCst);
    }
}

/// Whether the process `pid` is alive (Linux: `/proc/<pid>` exists; elsewhere assumed so).
fn process_alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// Removes the staging folders in `home` left by processes that no longer exist.
fn remove_stale_staging(home: &Path) {
    let Ok(entries) = std::fs::read_dir(home) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(STAGING_PREFIX)) else {
            continue;
        };
        let pid = rest.split('-').next().and_then(|p| p.parse::<u32>().ok());
        if pid.is_some_and(|p| p != std::process::id() && !process_alive(p)) {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// One output in the manifest.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ManifestEntry {
    /// File name inside the output folder.
    pub name: String,
    /// Size [bytes].
    pub bytes: u64,
    /// SHA-256, lower-case hex.
    pub sha256: String,
}

/// `manifest.json`: every output of the run that wrote the folder.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// impmap's version.
    pub impmap_version: String,
    /// When the outputs were moved into place, UTC, RFC 3339.
    pub date: String,
    /// The outputs, by name.
    pub files: Vec<ManifestEntry>,
}

/// Most bytes of a `manifest.json` that is read back: a manifest lists a few hundred files at
/// most (about 150 bytes each), so a larger one is not impmap's and is ignored.
pub const MAX_MANIFEST_BYTES: u64 = 4 << 20;

/// Whether `name`, read from a manifest, may name one of a command's outputs: a plain file
/// name (one normal path component: no separator, not `.` or `..`, not absolute, no NUL) that
/// is not impmap's own bookkeeping (the manifest, the lock, staging folders and temporary
/// files all start with `.impmap-` or are [`MANIFEST_FILE`]).
#[must_use]
pub fn is_plain_output_name(name: &str) -> bool {
    let mut parts = Path::new(name).components();
    matches!(
        (parts.next(), parts.next()),
        (Some(std::path::Component::Normal(n)), None) if n == std::ffi::OsStr::new(name)
    ) && !name.contains(['/', '\\', '\0'])
        && !name.starts_with(".impmap-")
        && name != MANIFEST_FILE
}

/// The regular file (not a symlink, a device or a folder) `name` of `dir`, when `name` is a
/// plain output name ([`is_plain_output_name`]): the only files a manifest may make a run read
/// or remove.
fn listed_file(dir: &Path, name: &str) -> Option<PathBuf> {
    if !is_plain_output_name(name) {
        return None;
    }
    let path = dir.join(name);
    std::fs::symlink_metadata(&path)
        .is_ok_and(|m| m.file_type().is_file())
        .then_some(path)
}

impl Manifest {
    /// Reads the manifest of `dir`, if there is a valid one: a regular file (not a symlink) of
    /// at most [`MAX_MANIFEST_BYTES`] holding a manifest's JSON. Anything else is no manifest.
    #[must_use]
    pub fn read(dir: &Path) -> Option<Self> {
        use std::io::Read;
        let path = dir.join(MANIFEST_FILE);
        let meta = std::fs::symlink_metadata(&path).ok()?;
        if !meta.file_type().is_file() || meta.len() > MAX_MANIFEST_BYTES {
            return None;
        }
        let mut text = String::new();
        std::fs::File::open(&path)
            .ok()?
            .take(MAX_MANIFEST_BYTES + 1)
            .read_to_string(&mut text)
            .ok()?;
        if text.len() as u64 > MAX_MANIFEST_BYTES {
            return None;
        }
        serde_json::from_str(&text).ok()
    }

    /// Whether every file the manifest lists is in `dir` with its size and SHA-256: `false`
    /// for a folder a run left incomplete (or that was changed since), and for a manifest that
    /// lists anything but plain file names of regular files in `dir` (a path, a symlink).
    #[must_use]
    pub fn matches(&self, dir: &Path) -> bool {
        self.files.iter().all(|f| {
            listed_file(dir, &f.name).is_some_and(|path| {
                crate::io::provenance::sha256_file(&path)
                    .is_ok_and(|(sha, bytes)| sha == f.sha256 && bytes == f.bytes)
            })
        })
    }
}

/// The outputs of one command, staged before they reach their folder.
///
/// `Staged::new(target)` creates `target` if needed, locks it and creates an empty staging
/// folder `.impmap-staging-*` inside it (so always on `target`'s file system); the command
/// renders every output into [`Staged::dir`]; then [`Staged::commit`] renames each staged file
/// into `target`, replacing files of the same name and leaving every other entry of `target`
/// alone. Dropping a `Staged` without committing (any error before the move) removes the
/// staging folder and leaves `target` as it was (removed again if this run created it).
#[derive(Debug)]
pub struct Staged {
    target: PathBuf,
    /// The staging folder; `None` once removed (in [`Drop`]).
    staging: Option<TempDir>,
    /// The advisory lock on the output folder and its file, held until `self` is dropped.
    lock: Option<(std::fs::File, PathBuf)>,
    /// The folders [`Staged::new`] created (the output folder and missing parents), innermost
    /// first: removed again on drop when they are empty (the run wrote nothing).
    created: Vec<PathBuf>,
}

impl Drop for Staged {
    fn drop(&mut self) {
        let staging = self.staging.take();
        let staging_path = staging.as_ref().map(|s| s.path().to_path_buf());
        let lock_path = self.lock.as_ref().map(|(_, p)| p.clone());
        if let Ok(mut debris) = ACTIVE_STAGING.lock() {
            debris.retain(|d| match d {
                Debris::Staging(p) => Some(p) != staging_path.as_ref(),
                Debris::Lock(p) => Some(p) != lock_path.as_ref(),
                Debris::Created(p) => !self.created.contains(p),
            });
        }
        drop(staging);
        // Unlinked while still held: a run that opened it meanwhile sees a stale file and
        // retries ([`take_lock`]).
        if let Some((file, path)) = self.lock.take() {
            let _ = std::fs::remove_file(&path);
            drop(file);
        }
        for dir in &self.created {
            // Only an empty folder goes: one that holds outputs or partial results stays.
            let _ = std::fs::remove_dir(dir);
        }
    }
}

/// Creates `dir` and its missing parents; returns the folders it created, innermost first.
fn create_missing(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut missing = Vec::new();
    let mut at = Some(dir);
    while let Some(d) = at.filter(|d| !d.as_os_str().is_empty()) {
        if std::fs::symlink_metadata(d).is_ok() {
            break;
        }
        missing.push(d.to_path_buf());
        at = d.parent();
    }
    let mut created = Vec::with_capacity(missing.len());
    for d in missing.iter().rev() {
        match std::fs::create_dir(d) {
            Ok(()) => created.push(d.clone()),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && d.is_dir() => {}
            Err(e) => {
                for c in created.iter().rev() {
                    let _ = std::fs::remove_dir(c);
                }
                return Err(e);
            }
        }
    }
    created.reverse();
    Ok(created)
}

/// Takes the advisory lock `path` of the output folder `target`, failing at once when another
/// run holds it. The lock file is removed by its holder when done; a lock taken on a file that
/// was removed meanwhile is retried on the new one.
fn take_lock(path: &Path, target: &Path) -> AppResult<std::fs::File> {
    let io = |source| AppError::Io {
        path: path.to_path_buf(),
        source,
    };
    for _ in 0..100 {
        let open = || {
            std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(path)
        };
        let file = match open() {
            // The folder was removed meanwhile (a run that created it failed and left it
            // empty): create it again.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                std::fs::create_dir_all(target).map_err(|source| AppError::Io {
                    path: target.to_path_buf(),
                    source,
                })?;
                continue;
            }
            r => r.map_err(io)?,
        };
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(AppError::Output(format!(
                    "{}: another impmap run is writing this output folder (it holds {}); wait for it to finish or choose another --out",
                    target.display(),
                    path.display()
                )))
            }
            Err(std::fs::TryLockError::Error(source)) => return Err(io(source)),
        }
        if same_file(&file, path) {
            return Ok(file);
        }
    }
    Err(AppError::Output(format!(
        "{}: could not take the lock {} (it kept being replaced)",
        target.display(),
        path.display()
    )))
}

/// Whether the open `file` is still the one at `path`.
fn same_file(file: &std::fs::File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), std::fs::metadata(path)) {
            (Ok(a), Ok(b)) => a.ino() == b.ino() && a.dev() == b.dev(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (file, path);
        true
    }
}

/// Checks that `target` can be an output folder: absent, or an existing folder; and not one
/// that holds far more than a run's outputs — the root `/`, the home folder (`$HOME`), or a
/// folder that contains the current one (`..`). The current folder itself and every folder
/// below it may be used.
///
/// # Errors
/// [`AppError::Usage`] naming `target` when it exists and is not a folder, or is one of the
/// folders above.
pub fn check_target(target: &Path) -> AppResult<()> {
    if let Ok(m) = std::fs::metadata(target) {
        if !m.is_dir() {
            return Err(AppError::Usage(format!(
                "{}: is a file, not a folder; give --out a folder for the outputs",
                target.display()
            )));
        }
    }
    let folder = canonical(target);
    let refuse = |why: &str| {
        Err(AppError::Usage(format!(
            "{}: {why}, so it cannot be an output folder; give --out a folder of its own for the outputs (e.g. {})",
            target.display(),
            target.join("results").display()
        )))
    };
    if folder.parent().is_none() {
        return Err(AppError::Usage(format!(
            "{}: the root folder cannot be an output folder; give --out a folder of its own for the outputs",
            target.display()
        )));
    }
    let home = std::env::var_os("HOME")
        .filter(|h| !h.is_empty())
        .and_then(|h| Path::new(&h).canonicalize().ok());
    if home.as_ref() == Some(&folder) {
        return Err(AppError::Usage(format!(
            "{}: the home folder cannot be an output folder; give --out a folder of its own for the outputs (e.g. {})",
            target.display(),
            target.join("results").display()
        )));
    }
    if let Ok(cwd) = std::env::current_dir().and_then(|d| d.canonicalize()) {
        if cwd != folder && cwd.starts_with(&folder) {
            return refuse("contains the current folder");
        }
    }
    Ok(())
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
        protect_input(input);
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
    /// Creates the output folder `target` (and its missing parents) if needed, takes its lock
    /// ([`LOCK_FILE`] inside it) and creates the staging folder inside it, so the final renames
    /// never cross a file system, even when `target` is a mount point. The staging folder is
    /// removed when `self` is dropped, and so are the folders created here if they are left
    /// empty.
    ///
    /// # Errors
    /// As [`check_target`]; [`AppError::Output`] when another run holds the lock;
    /// [`AppError::Io`] naming the folder that cannot be created or hold the staging folder.
    pub fn new(target: &Path) -> AppResult<Self> {
        check_target(target)?;
        let created = create_missing(target).map_err(|source| AppError::Io {
            path: target.to_path_buf(),
            source,
        })?;
        let undo = |created: &[PathBuf]| {
            for d in created {
                let _ = std::fs::remove_dir(d);
            }
        };
        let lock_path = target.join(LOCK_FILE);
        let lock = match take_lock(&lock_path, target) {
            Ok(l) => l,
            Err(e) => {
                undo(&created);
                return Err(e);
            }
        };
        remove_stale_staging(target);
        let prefix = format!("{STAGING_PREFIX}{}-", std::process::id());
        let staging = match tempfile::Builder::new().prefix(&prefix).tempdir_in(target) {
            Ok(s) => s,
            Err(source) => {
                let _ = std::fs::remove_file(&lock_path);
                undo(&created);
                return Err(AppError::Io {
                    path: target.to_path_buf(),
                    source,
                });
            }
        };
        if let Ok(mut debris) = ACTIVE_STAGING.lock() {
            debris.push(Debris::Staging(staging.path().to_path_buf()));
            debris.push(Debris::Lock(lock_path.clone()));
            debris.extend(created.iter().cloned().map(Debris::Created));
        }
        Ok(Self {
            target: target.to_path_buf(),
            staging: Some(staging),
            lock: Some((lock, lock_path)),
            created,
        })
    }

    /// The staging folder: write every output of the command here.
    #[must_use]
    pub fn dir(&self) -> &Path {
        self.staging
            .as_ref()
            .map_or_else(|| self.target.as_path(), TempDir::path)
    }

    /// Moves every staged file into the output folder (created if needed), in name order with
    /// [`LAST_FILE`] last; removes the outputs of the previous run that its manifest lists,
    /// this run does not produce and nobody changed since; writes [`MANIFEST_FILE`] last of
    /// all; then removes the staging folder.
    ///
    /// Before anything is created or moved, every destination is checked: an existing folder
    /// where a staged file should go is an error, and the output folder is left untouched.
    ///
    /// Nothing a run read ([`protect_input`]) is replaced or removed.
    ///
    /// # Errors
    /// [`AppError::Output`] naming a destination that is a folder; [`AppError::Usage`] naming
    /// one that is an input of the run, or the output folder when it has become a file
    /// ([`check_target`]); [`AppError::Io`] naming the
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
                return Err(AppError::Output(format!(
                    "{}: is a folder, so the output file of that name cannot replace it; nothing was written to {}",
                    dest.display(),
                    self.target.display()
                )));
            }
            if is_input(&dest) {
                return Err(AppError::Usage(format!(
                    "{}: is an input of this run, so the output of that name cannot replace it; nothing was written to {}",
                    dest.display(),
                    self.target.display()
                )));
            }
        }
        // The manifest of what is about to land, from the staged files.
        let mut files = Vec::with_capacity(names.len());
        for name in &names {
            let path = self.dir().join(name);
            let (sha256, bytes) = crate::io::provenance::sha256_file(&path).map_err(io(&path))?;
            files.push(ManifestEntry {
                name: name.to_string_lossy().into_owned(),
                bytes,
                sha256,
            });
        }
        let previous = Manifest::read(&self.target);
        std::fs::create_dir_all(&self.target).map_err(io(&self.target))?;
        // Without a manifest the folder is incomplete until the last move.
        let manifest_path = self.target.join(MANIFEST_FILE);
        if manifest_path.is_file() {
            std::fs::remove_file(&manifest_path).map_err(io(&manifest_path))?;
        }
        for name in &names {
            let dest = self.target.join(name);
            std::fs::rename(self.dir().join(name), &dest).map_err(io(&dest))?;
        }
        // The previous run's own outputs that this run does not produce, if unchanged.
        // Only a plain file name of a regular file in the folder is removed: never a path
        // (`../x`, `/x`), a symlink or anything else a crafted manifest could point at.
        if let Some(prev) = previous {
            for old in prev
                .files
                .iter()
                .filter(|o| !files.iter().any(|f| f.name == o.name))
            {
                let Some(path) = listed_file(&self.target, &old.name) else {
                    continue;
                };
                // Nothing this run read goes, however it was named.
                if is_input(&path) {
                    continue;
                }
                if crate::io::provenance::sha256_file(&path)
                    .is_ok_and(|(sha, bytes)| sha == old.sha256 && bytes == old.bytes)
                {
                    std::fs::remove_file(&path).map_err(io(&path))?;
                }
            }
        }
        let manifest = Manifest {
            impmap_version: crate::io::provenance::VERSION.to_string(),
            date: crate::io::provenance::rfc3339(std::time::SystemTime::now()),
            files,
        };
        let mut json =
            serde_json::to_vec_pretty(&manifest).map_err(|e| AppError::Usage(format!("manifest: {e}")))?;
        json.push(b'\n');
        write_atomic(&manifest_path, &json)?;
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
    let mut tmp = temp_beside(path, suffix)?;
    fill(&mut tmp)?;
    persist_temp(tmp, path)
}

/// A temporary file named `.impmap-*<suffix>` in the folder of `path` (created if missing),
/// with the permissions of an ordinary output (0644): the first half of an atomic write that
/// is filled over time, e.g. a CSV streamed during a run. [`persist_temp`] moves it into place;
/// dropping it removes it.
///
/// # Errors
/// [`AppError::Io`] naming `path`.
pub fn temp_beside(path: &Path, suffix: &str) -> AppResult<NamedTempFile> {
    let io = |source| AppError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(io)?;
    let tmp = tempfile::Builder::new()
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
    Ok(tmp)
}

/// Syncs the temporary file `tmp` (from [`temp_beside`]) and renames it to `path`.
///
/// # Errors
/// [`AppError::Io`] naming `path`.
pub fn persist_temp(tmp: NamedTempFile, path: &Path) -> AppResult<()> {
    let io = |source| AppError::Io {
        path: path.to_path_buf(),
        source,
    };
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

    /// The output folder holds its own staging folder, so the final renames stay on its file
    /// system (it may be a mount point); a new one is created for it, and removed again when
    /// nothing was committed.
    #[test]
    fn staging_lives_on_the_targets_file_system() {
        let root = tempfile::tempdir().unwrap();
        let existing = root.path().join("existing");
        std::fs::create_dir(&existing).unwrap();
        let staged = Staged::new(&existing).unwrap();
        assert_eq!(staged.dir().parent(), Some(existing.as_path()));
        std::fs::write(staged.dir().join(LAST_FILE), "{}").unwrap();
        staged.commit().unwrap();
        assert_eq!(
            names(&existing),
            vec![MANIFEST_FILE.to_string(), LAST_FILE.to_string()]
        );

        let fresh = root.path().join("fresh");
        let staged = Staged::new(&fresh).unwrap();
        assert_eq!(staged.dir().parent(), Some(fresh.as_path()));
        drop(staged);
        assert_eq!(names(root.path()), vec!["existing".to_string()]);
    }

    /// A manifest written by `name, bytes` of the files `(name, content)`.
    fn manifest_of(entries: &[(&str, &[u8])]) -> String {
        let files: Vec<ManifestEntry> = entries
            .iter()
            .map(|(name, bytes)| ManifestEntry {
                name: (*name).to_string(),
                bytes: bytes.len() as u64,
                sha256: crate::io::provenance::sha256_hex(bytes),
            })
            .collect();
        serde_json::to_string(&Manifest {
            impmap_version: "0".into(),
            date: "1970-01-01T00:00:00Z".into(),
            files,
        })
        .unwrap()
    }

    fn commit_one(target: &Path) {
        let staged = Staged::new(target).unwrap();
        write_atomic(&staged.dir().join(LAST_FILE), b"{}").unwrap();
        staged.commit().unwrap();
    }

    #[test]
    fn only_plain_file_names_may_be_outputs() {
        for ok in ["a.csv", "summary.json", "smm_mass.svg", "..a", "a..b"] {
            assert!(is_plain_output_name(ok), "{ok}");
        }
        for bad in [
            "",
            ".",
            "..",
            "../a",
            "a/b",
            "/a",
            "a/",
            "./a",
            "a\\b",
            "a\0b",
            MANIFEST_FILE,
            LOCK_FILE,
            ".impmap-staging-1-x",
            ".impmap-abc.tmp",
        ] {
            assert!(!is_plain_output_name(bad), "{bad:?}");
        }
    }

    /// A crafted manifest that lists files outside the folder by a relative or an absolute
    /// path, with their true size and SHA-256, removes neither; nor a symlink it lists, nor the
    /// file the symlink points to.
    #[test]
    fn a_crafted_manifest_removes_nothing_outside_the_folder() {
        let root = tempfile::tempdir().unwrap();
        let victim = root.path().join("victim");
        std::fs::create_dir(&victim).unwrap();
        let keep = victim.join("keep.txt");
        let other = victim.join("other.txt");
        std::fs::write(&keep, b"precious").unwrap();
        std::fs::write(&other, b"also precious").unwrap();
        let target = root.path().join("out");
        std::fs::create_dir(&target).unwrap();
        #[cfg(unix)]
        std::os::unix::fs::symlink(&other, target.join("link.txt")).unwrap();
        std::fs::write(target.join("old.csv"), b"old").unwrap();
        let abs = keep.to_str().unwrap().to_string();
        std::fs::write(
            target.join(MANIFEST_FILE),
            manifest_of(&[
                ("../victim/keep.txt", b"precious"),
                (&abs, b"precious"),
                ("link.txt", b"also precious"),
                ("old.csv", b"old"),
            ]),
        )
        .unwrap();
        commit_one(&target);
        assert_eq!(std::fs::read(&keep).unwrap(), b"precious");
        assert_eq!(std::fs::read(&other).unwrap(), b"also precious");
        #[cfg(unix)]
        assert!(std::fs::symlink_metadata(target.join("link.txt")).is_ok_and(|m| m.file_type().is_symlink()));
        // The plain name of a regular output is still cleaned.
        assert!(!target.join("old.csv").exists());
    }

    /// A manifest beyond [`MAX_MANIFEST_BYTES`], a symlinked one, or one of another shape is
    /// no manifest: nothing is cleaned, and the commit succeeds.
    #[test]
    fn an_oversized_or_misshapen_manifest_is_ignored() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("old.csv"), b"old").unwrap();
        let mut big = manifest_of(&[("old.csv", b"old")]);
        big.push_str(&" ".repeat(MAX_MANIFEST_BYTES as usize));
        std::fs::write(target.join(MANIFEST_FILE), &big).unwrap();
        commit_one(&target);
        assert_eq!(std::fs::read(target.join("old.csv")).unwrap(), b"old");

        std::fs::write(target.join(MANIFEST_FILE), r#"{"files": "old.csv"}"#).unwrap();
        commit_one(&target);
        assert_eq!(std::fs::read(target.join("old.csv")).unwrap(), b"old");

        #[cfg(unix)]
        {
            let elsewhere = root.path().join("m.json");
            std::fs::write(&elsewhere, manifest_of(&[("old.csv", b"old")])).unwrap();
            std::fs::remove_file(target.join(MANIFEST_FILE)).unwrap();
            std::os::unix::fs::symlink(&elsewhere, target.join(MANIFEST_FILE)).unwrap();
            assert!(Manifest::read(&target).is_none());
            std::os::unix::fs::symlink("/dev/zero", root.path().join("zero")).unwrap();
            std::fs::rename(root.path().join("zero"), target.join(MANIFEST_FILE)).unwrap();
            assert!(Manifest::read(&target).is_none());
        }
    }

    /// `matches` reads only plain names of regular files: a manifest listing a path, or a
    /// device, does not match (and is not read through).
    #[cfg(unix)]
    #[test]
    fn matches_reads_no_path_and_no_device() {
        let root = tempfile::tempdir().unwrap();
        std::fs::write(root.path().join("a.csv"), b"a").unwrap();
        let inside: Manifest = serde_json::from_str(&manifest_of(&[("a.csv", b"a")])).unwrap();
        assert!(inside.matches(root.path()));
        let sub = root.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let outside: Manifest = serde_json::from_str(&manifest_of(&[("../a.csv", b"a")])).unwrap();
        assert!(!outside.matches(&sub));
        std::os::unix::fs::symlink("/dev/zero", sub.join("z.csv")).unwrap();
        let device: Manifest = serde_json::from_str(&manifest_of(&[("z.csv", b"")])).unwrap();
        assert!(!device.matches(&sub));
    }

    /// A file registered as an input is neither removed by the cleanup of stale outputs nor
    /// replaced by an output of its name, as named or through a symlink.
    #[test]
    fn inputs_are_neither_cleaned_nor_replaced() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("input.toml"), b"read me").unwrap();
        std::fs::write(target.join("stale.csv"), b"old").unwrap();
        std::fs::write(
            target.join(MANIFEST_FILE),
            manifest_of(&[("input.toml", b"read me"), ("stale.csv", b"old")]),
        )
        .unwrap();
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(target.join("input.toml"), root.path().join("link.toml")).unwrap();
            protect_input(&root.path().join("link.toml"));
        }
        #[cfg(not(unix))]
        protect_input(&target.join("input.toml"));
        commit_one(&target);
        assert_eq!(std::fs::read(target.join("input.toml")).unwrap(), b"read me");
        assert!(!target.join("stale.csv").exists());

        let staged = Staged::new(&target).unwrap();
        write_atomic(&staged.dir().join("input.toml"), b"new").unwrap();
        let e = staged.commit().unwrap_err();
        assert!(
            matches!(&e, AppError::Usage(m) if m.contains("is an input of this run")),
            "{e}"
        );
        assert_eq!(std::fs::read(target.join("input.toml")).unwrap(), b"read me");
    }

    /// One lock per folder: held through one name of the folder, it refuses a run through
    /// another (a symlink), whether the folder existed first or not.
    #[cfg(unix)]
    #[test]
    fn one_lock_per_folder_whatever_names_it() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        let held = Staged::new(&target).unwrap();
        assert!(target.join(LOCK_FILE).is_file());
        std::os::unix::fs::symlink(&target, root.path().join("alias")).unwrap();
        for other in [target.clone(), root.path().join("alias"), target.join(".")] {
            let e = Staged::new(&other).unwrap_err();
            assert!(
                matches!(&e, AppError::Output(m) if m.contains("another impmap run is writing this output folder")),
                "{e}"
            );
            assert_eq!(e.exit_code(), 1);
        }
        drop(held);
        assert!(!target.exists(), "the empty folder it created is left");
        assert!(Staged::new(&target).is_ok());
    }

    #[test]
    fn an_uncommitted_set_creates_nothing_and_leaves_no_staging() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("sub").join("out");
        let staged = Staged::new(&target).unwrap();
        write_atomic(&staged.dir().join("a.csv"), b"a").unwrap();
        assert!(staged.dir().starts_with(&target));
        drop(staged);
        assert!(!target.exists());
        // The parent it created for the output folder goes too.
        assert!(names(root.path()).is_empty());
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
        assert_eq!(names(&target), ["a.csv", MANIFEST_FILE, "notes.txt", LAST_FILE]);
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
            matches!(&e, AppError::Output(m) if m.contains("b.png") && m.contains("is a folder")),
            "{e}"
        );
        // An output that could not be written, not a usage error.
        assert_eq!(e.exit_code(), 1);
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
