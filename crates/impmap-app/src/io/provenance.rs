//! The `provenance` block of every `summary.json`: which impmap produced it, when, and from
//! exactly what input (see `docs/results.md`).

use serde::Serialize;
use std::time::{SystemTime, UNIX_EPOCH};

/// The impmap version, `CARGO_PKG_VERSION`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit the binary was built from, when the build could tell (see `build.rs`).
pub const GIT_COMMIT: Option<&str> = option_env!("IMPMAP_GIT_COMMIT");

/// Who produced a summary, when, and from what.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Provenance {
    /// The command that ran (`paper`, `simulate`, `experiment`, `replay`).
    pub command: String,
    /// [`VERSION`].
    pub impmap_version: String,
    /// [`GIT_COMMIT`]; `null` when unknown.
    pub git_commit: Option<String>,
    /// When the summary was written, UTC, RFC 3339 (`2026-01-31T12:34:56Z`).
    pub date: String,
    /// The input it ran.
    pub input: InputRecord,
}

/// The exact input of a run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct InputRecord {
    /// `scenario` (paper, simulate) or `experiment` (experiment, replay).
    pub kind: String,
    /// The input file as named on the command line, or the embedded file's name.
    pub file: String,
    /// Its whole text, verbatim.
    pub text: String,
    /// The force log: the one a replay fed, or a scenario's `force.csv`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log: Option<LogRecord>,
}

/// A force log, identified by its content.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LogRecord {
    /// As named on the command line.
    pub path: String,
    /// Size [bytes].
    pub bytes: u64,
    /// Lines, the header included.
    pub lines: usize,
    /// SHA-256 of the bytes, lower-case hex.
    pub sha256: String,
}

impl LogRecord {
    /// The record of the log `bytes` read from `path`.
    #[must_use]
    pub fn of(path: &str, bytes: &[u8]) -> Self {
        let lines = bytes.iter().filter(|&&b| b == b'\n').count()
            + usize::from(bytes.last().is_some_and(|&b| b != b'\n'));
        Self {
            path: path.to_string(),
            bytes: bytes.len() as u64,
            lines,
            sha256: sha256_hex(bytes),
        }
    }
}

impl Provenance {
    /// The provenance of a run of `command` on `input`, dated now.
    #[must_use]
    pub fn now(command: &str, input: InputRecord) -> Self {
        Self {
            command: command.to_string(),
            impmap_version: VERSION.to_string(),
            git_commit: GIT_COMMIT.map(str::to_string),
            date: rfc3339(SystemTime::now()),
            input,
        }
    }

    /// One line for a report: version, commit, date and input file.
    #[must_use]
    pub fn line(&self) -> String {
        let commit = self.git_commit.as_deref().map_or_else(
            || "commit unknown".to_string(),
            |c| format!("commit {}", &c[..c.len().min(12)]),
        );
        let mut s = format!(
            "impmap {}, {commit}: {} run at {} on {}",
            self.impmap_version, self.command, self.date, self.input.file
        );
        if let Some(log) = &self.input.log {
            s.push_str(&format!(
                " with the log {} ({} bytes, {} lines, SHA-256 {})",
                log.path, log.bytes, log.lines, log.sha256
            ));
        }
        s
    }
}

/// `t` as UTC RFC 3339 with whole seconds (`1970-01-01T00:00:00Z` for times before 1970).
#[must_use]
pub fn rfc3339(t: SystemTime) -> String {
    let secs = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// Year, month, day of the `days`-th day after 1970-01-01 (proleptic Gregorian calendar;
/// H. Hinnant's `civil_from_days`).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// SHA-256 (FIPS 180-4) of `data`, lower-case hex.
#[must_use]
pub fn sha256_hex(data: &[u8]) -> String {
    use sha2::Digest;
    hex(&sha2::Sha256::digest(data))
}

/// SHA-256 of the file at `path`, read in blocks (memory stays flat for large outputs), and
/// its size [bytes].
///
/// # Errors
/// The read error.
pub fn sha256_file(path: &std::path::Path) -> std::io::Result<(String, u64)> {
    use sha2::Digest;
    use std::io::Read;
    let mut f = std::fs::File::open(path)?;
    let mut h = sha2::Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut n = 0u64;
    loop {
        let k = f.read(&mut buf)?;
        if k == 0 {
            break;
        }
        h.update(&buf[..k]);
        n += k as u64;
    }
    Ok((hex(&h.finalize()), n))
}

/// Lower-case hex of `bytes`.
fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write as _;
    bytes
        .iter()
        .fold(String::with_capacity(2 * bytes.len()), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn sha256_known_vectors() {
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            sha256_hex(b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"
        );
    }

    #[test]
    fn rfc3339_dates() {
        assert_eq!(rfc3339(UNIX_EPOCH), "1970-01-01T00:00:00Z");
        let t = UNIX_EPOCH + Duration::from_secs(951_782_400 + 3_661); // 2000-02-29 01:01:01
        assert_eq!(rfc3339(t), "2000-02-29T01:01:01Z");
        let t = UNIX_EPOCH + Duration::from_secs(1_735_689_599); // 2024-12-31 23:59:59
        assert_eq!(rfc3339(t), "2024-12-31T23:59:59Z");
    }

    #[test]
    fn log_record_counts_lines() {
        assert_eq!(LogRecord::of("a", b"t,Fx,Fy\n0,1,2\n").lines, 2);
        assert_eq!(LogRecord::of("a", b"t,Fx,Fy\n0,1,2").lines, 2);
        assert_eq!(LogRecord::of("a", b"").lines, 0);
    }
}
