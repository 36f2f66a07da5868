//! Output folders a user can trust: `manifest.json` lists every output with its size and
//! SHA-256; a run removes the previous run's own outputs it does not produce again (unless
//! changed since) and never a file no manifest lists; a second run on a locked folder fails at
//! once; staging folders of dead processes are removed by the next run; SIGTERM removes the
//! run's own staging folder.

use crate::common;
use common::*;
use std::path::Path;

fn short(methods: &str) -> String {
    let t = replace_line(&first_pulse_only(CANONICAL), "end_time =", "end_time = 1.0");
    replace_line(&t, "methods =", &format!("methods = {methods}"))
}

fn sha(path: &Path) -> String {
    use sha2::Digest;
    let bytes = std::fs::read(path).unwrap();
    sha2::Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn the_manifest_lists_every_output_and_stale_outputs_go() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), short("[\"smm\", \"cct\", \"ldmm\"]")).unwrap();
    let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let res = dir.path().join("res");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(res.join("manifest.json")).unwrap()).unwrap();
    let files = m["files"].as_array().unwrap();
    let mut listed: Vec<String> = files
        .iter()
        .map(|f| f["name"].as_str().unwrap().to_string())
        .collect();
    listed.sort();
    let mut on_disk: Vec<String> = listing(&res)
        .into_iter()
        .filter(|n| n != "manifest.json")
        .collect();
    on_disk.sort();
    assert_eq!(listed, on_disk);
    for f in files {
        let p = res.join(f["name"].as_str().unwrap());
        assert_eq!(f["bytes"].as_u64().unwrap(), std::fs::metadata(&p).unwrap().len());
        assert_eq!(f["sha256"].as_str().unwrap(), sha(&p), "{p:?}");
    }
    // A user's file, and a former output the user edited, survive the next run; the former
    // outputs of SMM and CCT, unchanged, go.
    std::fs::write(res.join("notes.txt"), "mine").unwrap();
    std::fs::write(res.join("cct_mass.svg"), "edited").unwrap();
    std::fs::write(dir.path().join("s.toml"), short("[\"ldmm\"]")).unwrap();
    let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let now = listing(&res);
    assert!(
        now.contains(&"notes.txt".to_string()) && now.contains(&"cct_mass.svg".to_string()),
        "{now:?}"
    );
    assert!(
        !now.iter().any(|n| n.starts_with("smm_") || n == "cct_mass.png"),
        "{now:?}"
    );
    assert!(now.contains(&"ldmm_mass.svg".to_string()));
    assert!(!now.iter().any(|n| n.starts_with(".impmap-")), "{now:?}");
}

#[test]
fn a_locked_folder_is_refused_and_dead_staging_is_removed() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), short("[\"ldmm\"]")).unwrap();
    let res = dir.path().join("res");
    std::fs::create_dir(&res).unwrap();
    // Debris of a process that no longer exists, and of this (live) process.
    let dead = res.join(".impmap-staging-999999999-abc");
    std::fs::create_dir(&dead).unwrap();
    std::fs::write(dead.join("timeseries.csv"), "x").unwrap();
    let live = res.join(format!(".impmap-staging-{}-abc", std::process::id()));
    std::fs::create_dir(&live).unwrap();
    // Another writer holds the folder's lock.
    let lock = std::fs::File::create(res.join(".impmap-lock")).unwrap();
    lock.lock().unwrap();
    let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "res"]);
    // An output that cannot be written, not a usage error.
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("another impmap run is writing this output folder"),
        "{}",
        stderr(&o)
    );
    assert!(!res.join("summary.json").exists());
    lock.unlock().unwrap();
    let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!dead.exists(), "the dead process's staging folder is left");
    assert!(live.exists(), "a live process's staging folder was removed");
    assert!(res.join("summary.json").is_file());
}

#[cfg(unix)]
#[test]
fn sigterm_removes_the_runs_staging_folder() {
    let dir = tempfile::tempdir().unwrap();
    let t = replace_line(&first_pulse_only(CANONICAL), "end_time =", "end_time = 5000.0");
    let t = replace_line(&t, "output_interval =", "output_interval = 10.0");
    std::fs::write(dir.path().join("long.toml"), t).unwrap();
    let res = dir.path().join("res");
    std::fs::create_dir(&res).unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_impmap"))
        .current_dir(dir.path())
        .args(["simulate", "long.toml", "--out", "res"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let staging = || {
        listing(&res)
            .into_iter()
            .filter(|n| n.starts_with(".impmap-staging-"))
            .count()
    };
    let started = std::time::Instant::now();
    while staging() == 0 && started.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert_eq!(staging(), 1, "the run's staging folder never appeared");
    let killed = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert_eq!(staging(), 0, "staging left: {:?}", listing(&res));
    assert!(listing(&res).is_empty(), "{:?}", listing(&res));
}

/// A results folder someone else produced may carry a crafted manifest that lists files
/// outside it, by a relative or an absolute path, with their true size and SHA-256: refreshing
/// the folder removes neither, nor a listed symlink or the file it points to.
#[test]
fn a_crafted_manifest_deletes_nothing_outside_the_output_folder() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), short("[\"ldmm\"]")).unwrap();
    let victim = dir.path().join("victim");
    std::fs::create_dir(&victim).unwrap();
    std::fs::write(victim.join("keep.txt"), "precious").unwrap();
    std::fs::write(victim.join("abs.txt"), "precious too").unwrap();
    std::fs::write(victim.join("linked.txt"), "linked").unwrap();
    let res = dir.path().join("res");
    std::fs::create_dir(&res).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(victim.join("linked.txt"), res.join("link.txt")).unwrap();
    let entry = |name: &str, file: &Path| {
        serde_json::json!({
            "name": name,
            "bytes": std::fs::metadata(file).unwrap().len(),
            "sha256": sha(file),
        })
    };
    let manifest = serde_json::json!({
        "impmap_version": "0.0.0",
        "date": "2026-01-01T00:00:00Z",
        "files": [
            entry("../victim/keep.txt", &victim.join("keep.txt")),
            entry(victim.join("abs.txt").to_str().unwrap(), &victim.join("abs.txt")),
            entry("link.txt", &victim.join("linked.txt")),
        ],
    });
    std::fs::write(res.join("manifest.json"), manifest.to_string()).unwrap();
    let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(listing(&victim), ["abs.txt", "keep.txt", "linked.txt"]);
    assert_eq!(
        std::fs::read_to_string(victim.join("keep.txt")).unwrap(),
        "precious"
    );
    #[cfg(unix)]
    assert!(std::fs::symlink_metadata(res.join("link.txt")).is_ok_and(|m| m.file_type().is_symlink()));
    assert!(res.join("summary.json").is_file());
}

/// Whether a staging folder of a run is in `dir` or in `dir/res`.
fn staging_in(dir: &Path) -> bool {
    [dir.to_path_buf(), dir.join("res")].iter().any(|d| {
        std::fs::read_dir(d).is_ok_and(|mut e| {
            e.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().starts_with(".impmap-staging-")))
        })
    })
}

/// One lock per output folder, whatever exists yet: a run that starts while the folder does
/// not exist and a run that starts once it does (created meanwhile by `mkdir`, or by the first
/// run's checkpoint) take the same lock, so the second is refused while the first writes.
#[cfg(unix)]
#[test]
fn runs_on_either_side_of_the_folders_creation_take_one_lock() {
    let dir = tempfile::tempdir().unwrap();
    let t = replace_line(&first_pulse_only(CANONICAL), "end_time =", "end_time = 5000.0");
    let t = replace_line(&t, "output_interval =", "output_interval = 10.0");
    std::fs::write(dir.path().join("long.toml"), t).unwrap();
    std::fs::write(dir.path().join("s.toml"), short("[\"ldmm\"]")).unwrap();
    let res = dir.path().join("res");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_impmap"))
        .current_dir(dir.path())
        .args(["simulate", "long.toml", "--out", "res", "-q"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !staging_in(dir.path()) && started.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(staging_in(dir.path()), "the first run never started");
    std::fs::create_dir_all(&res).unwrap();
    let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "res"]);
    let _ = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let first = child.wait().unwrap();
    assert_eq!(first.code(), Some(130));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("another impmap run is writing this output folder"),
        "{}",
        stderr(&o)
    );
    assert!(!res.join("summary.json").exists());
    // Once the first run is gone the folder is free, and no lock file is left anywhere.
    let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let locks = |d: &Path| {
        listing(d)
            .into_iter()
            .filter(|n| n.starts_with(".impmap-lock"))
            .collect::<Vec<_>>()
    };
    assert!(locks(dir.path()).is_empty(), "{:?}", listing(dir.path()));
    assert!(locks(&res).is_empty(), "{:?}", listing(&res));
}

/// A lock file left by a process killed with SIGKILL (the lock itself died with it) is taken
/// by the next run and removed when it is done.
#[test]
fn a_killed_runs_lock_file_is_taken_and_removed() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), short("[\"ldmm\"]")).unwrap();
    let res = dir.path().join("res");
    std::fs::create_dir(&res).unwrap();
    std::fs::write(res.join(".impmap-lock"), "").unwrap();
    let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !listing(&res).iter().any(|n| n.starts_with(".impmap-lock")),
        "{:?}",
        listing(&res)
    );
    assert!(!listing(dir.path()).iter().any(|n| n.starts_with(".impmap-lock")));
}
