//! Reading input files with a bound: every scenario, experiment, sweep file and force log is
//! read through [`read_input`], which refuses a file that is not a regular file (`/dev/zero`,
//! a pipe, a folder) or is larger than [`MAX_INPUT_BYTES`] before reading it, and registers it
//! as an input of the run, so that no output replaces or removes it
//! ([`crate::io::output::protect_input`]).

use crate::error::{AppError, AppResult};
use std::io::Read;
use std::path::Path;

/// Most bytes of an input file: 256 MiB. A force log of 1e7 six-axis samples is about
/// 1 GB, but a replay holds at most 1e7 control periods; the shipped inputs are a few kB.
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// Checks that the open `file` at `path` is a regular file of at most [`MAX_INPUT_BYTES`];
/// returns its size.
///
/// # Errors
/// [`AppError::Io`] when it cannot be inspected; [`AppError::Input`] naming the file (and the
/// cap).
fn check(path: &Path, file: &std::fs::File) -> AppResult<u64> {
    let meta = file.metadata().map_err(|source| AppError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if !meta.is_file() {
        return Err(not_regular(path));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(too_big(path, meta.len()));
    }
    Ok(meta.len())
}

/// The refusal of `path`, which is not a regular file.
fn not_regular(path: &Path) -> AppError {
    AppError::Input(format!(
        "{}: not a regular file (a device, a pipe or a folder); give impmap a file",
        path.display()
    ))
}

/// The refusal of the file at `path` of `bytes` bytes, beyond the cap.
fn too_big(path: &Path, bytes: u64) -> AppError {
    AppError::Input(format!(
        "{}: {bytes} bytes; an input file may have at most {MAX_INPUT_BYTES} bytes ({} MiB)",
        path.display(),
        MAX_INPUT_BYTES >> 20
    ))
}

/// The bytes of the input file at `path`, read only when it is a regular file of at most
/// [`MAX_INPUT_BYTES`] (a file that grows while it is read is cut at the cap and refused);
/// registers it as an input of the run.
///
/// # Errors
/// [`AppError::Io`] when it cannot be opened or read; [`AppError::Input`] naming the file when
/// it is not a regular file or is too large.
pub fn read_input(path: &Path) -> AppResult<Vec<u8>> {
    let io = |source| AppError::Io {
        path: path.to_path_buf(),
        source,
    };
    // Inspected before it is opened: opening a pipe would wait for a writer.
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        return Err(not_regular(path));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    let len = check(path, &file)?;
    crate::io::output::protect_input(path);
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_big(path, bytes.len() as u64));
    }
    Ok(bytes)
}

/// [`read_input`] as UTF-8 text.
///
/// # Errors
/// As [`read_input`]; [`AppError::Io`] (`InvalidData`, the message of
/// `std::fs::read_to_string`) when it is not UTF-8.
pub fn read_input_text(path: &Path) -> AppResult<String> {
    String::from_utf8(read_input(path)?).map_err(|_| AppError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_regular_file_is_read_whole() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.toml");
        std::fs::write(&p, "name = \"a\"\n").unwrap();
        assert_eq!(read_input_text(&p).unwrap(), "name = \"a\"\n");
    }

    #[test]
    fn a_folder_and_a_file_beyond_the_cap_are_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_input(dir.path()).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}: not a regular file (a device, a pipe or a folder); give impmap a file",
                dir.path().display()
            )
        );
        let p = dir.path().join("big.csv");
        std::fs::File::create(&p)
            .unwrap()
            .set_len(MAX_INPUT_BYTES + 1)
            .unwrap();
        let e = read_input(&p).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}: 268435457 bytes; an input file may have at most 268435456 bytes (256 MiB)",
                p.display()
            )
        );
        assert_eq!(e.exit_code(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_refused_before_it_is_read() {
        let e = read_input(Path::new("/dev/zero")).unwrap_err();
        assert!(e.to_string().starts_with("/dev/zero: not a regular file"), "{e}");
    }
}
