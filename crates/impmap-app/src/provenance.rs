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
    const K: [u32; 64] = [
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
        0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
        0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
        0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
        0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
        0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
        0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2,
    ];
    let mut h: [u32; 8] = [
        0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19,
    ];
    let mut msg = data.to_vec();
    msg.push(0x80);
    while msg.len() % 64 != 56 {
        msg.push(0);
    }
    msg.extend_from_slice(&((data.len() as u64).wrapping_mul(8)).to_be_bytes());
    let mut w = [0u32; 64];
    for block in msg.chunks_exact(64) {
        for (i, c) in block.chunks_exact(4).enumerate() {
            w[i] = u32::from_be_bytes([c[0], c[1], c[2], c[3]]);
        }
        for i in 16..64 {
            let s0 = w[i - 15].rotate_right(7) ^ w[i - 15].rotate_right(18) ^ (w[i - 15] >> 3);
            let s1 = w[i - 2].rotate_right(17) ^ w[i - 2].rotate_right(19) ^ (w[i - 2] >> 10);
            w[i] = w[i - 16].wrapping_add(s0).wrapping_add(w[i - 7]).wrapping_add(s1);
        }
        let [mut a, mut b, mut c, mut d, mut e, mut f, mut g, mut hh] = h;
        for i in 0..64 {
            let s1 = e.rotate_right(6) ^ e.rotate_right(11) ^ e.rotate_right(25);
            let ch = (e & f) ^ (!e & g);
            let t1 = hh
                .wrapping_add(s1)
                .wrapping_add(ch)
                .wrapping_add(K[i])
                .wrapping_add(w[i]);
            let s0 = a.rotate_right(2) ^ a.rotate_right(13) ^ a.rotate_right(22);
            let maj = (a & b) ^ (a & c) ^ (b & c);
            let t2 = s0.wrapping_add(maj);
            hh = g;
            g = f;
            f = e;
            e = d.wrapping_add(t1);
            d = c;
            c = b;
            b = a;
            a = t1.wrapping_add(t2);
        }
        for (x, y) in h.iter_mut().zip([a, b, c, d, e, f, g, hh]) {
            *x = x.wrapping_add(y);
        }
    }
    h.iter().map(|x| format!("{x:08x}")).collect()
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
