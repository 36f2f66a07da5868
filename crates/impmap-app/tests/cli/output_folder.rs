//! An output folder gets a command's whole set of files or is left as it was: a file that
//! cannot be moved in (a folder of the same name is in the way) fails the command before any
//! file reaches the folder, a successful run replaces its own files and keeps every other
//! entry, and no staging folder is left behind either way.

use crate::common;
use common::*;
use std::path::Path;

/// Each command with the arguments before `--out`, and one of its output files.
const COMMANDS: [(&[&str], &str); 4] = [
    (&["paper"], "x.png"),
    (&["simulate", "p.toml"], "report.html"),
    (&["experiment"], "paths.png"),
    (&["replay", "push.csv"], "summary.json"),
];

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("p.toml"), CANONICAL).unwrap();
    std::fs::write(
        dir.path().join("push.csv"),
        include_str!("../../../../scenarios/example-push.csv"),
    )
    .unwrap();
    dir
}

fn run_into(dir: &Path, args: &[&str], out: &str) -> std::process::Output {
    let mut a = args.to_vec();
    a.extend(["--out", out]);
    impmap(dir, &a)
}

#[test]
fn a_folder_in_the_way_leaves_the_target_unchanged() {
    for (args, blocked) in COMMANDS {
        let dir = setup();
        let out = dir.path().join("res");
        std::fs::create_dir_all(out.join(blocked)).unwrap();
        std::fs::write(out.join("notes.txt"), "keep me").unwrap();
        let o = run_into(dir.path(), args, "res");
        assert!(!o.status.success(), "{args:?}: accepted");
        assert!(
            stderr(&o).contains(blocked) && stderr(&o).contains("is a folder"),
            "{args:?}: {}",
            stderr(&o)
        );
        let mut want = vec!["notes.txt".to_string(), blocked.to_string()];
        want.sort();
        assert_eq!(listing(&out), want, "{args:?}");
        assert!(listing(&out.join(blocked)).is_empty(), "{args:?}");
        assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "keep me");
        no_staging_left(dir.path());
        no_staging_left(&out);
    }
}

#[test]
fn a_run_into_a_used_folder_replaces_its_files_and_keeps_the_others() {
    for (args, _) in COMMANDS {
        let dir = setup();
        let out = dir.path().join("res");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("notes.txt"), "keep me").unwrap();
        std::fs::write(out.join("summary.json"), "stale").unwrap();
        let o = run_into(dir.path(), args, "res");
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(stdout(&o).contains("wrote res ("), "{args:?}: {}", stdout(&o));
        assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "keep me");
        // Replaced by the run's own summary.
        assert!(summary(&out).is_object(), "{args:?}");
        assert!(listing(&out).len() > 2, "{args:?}: {:?}", listing(&out));
        no_staging_left(dir.path());
        no_staging_left(&out);
    }
}

#[test]
fn a_fresh_nested_target_is_created_with_no_staging_left() {
    let dir = setup();
    let o = run_into(dir.path(), &["replay", "push.csv"], "a/b/res");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        listing(&dir.path().join("a/b/res")),
        ["commands.csv", "manifest.json", "summary.json"]
    );
    assert_eq!(listing(&dir.path().join("a/b")), ["res"]);
}

/// Folders that hold far more than a run's outputs are refused as output folders (exit 2,
/// before anything runs): the root `/`, the home folder, and any folder that contains the
/// current one (`..`). The current folder itself, and any folder below it, may be used.
#[test]
fn the_root_the_home_and_the_folders_above_the_current_one_are_refused() {
    let dir = setup();
    let work = dir.path().join("work");
    let home = dir.path().join("home");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::create_dir_all(&home).unwrap();
    let t = replace_line(&first_pulse_only(CANONICAL), "end_time =", "end_time = 1.0");
    std::fs::write(work.join("s.toml"), &t).unwrap();
    let run = |out: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_impmap"))
            .current_dir(&work)
            .env("HOME", &home)
            .args(["simulate", "s.toml", "-q", "--out", out])
            .output()
            .unwrap()
    };
    let home_s = home.to_str().unwrap().to_string();
    let parent = dir.path().to_str().unwrap().to_string();
    for (out, says) in [
        ("/", "/: the root folder cannot be an output folder"),
        (home_s.as_str(), "the home folder cannot be an output folder"),
        (
            "..",
            "..: contains the current folder, so it cannot be an output folder",
        ),
        (
            parent.as_str(),
            "contains the current folder, so it cannot be an output folder",
        ),
    ] {
        let o = run(out);
        assert_eq!(o.status.code(), Some(2), "--out {out}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(says),
            "--out {out}: expected {says:?} in {}",
            stderr(&o)
        );
    }
    assert_eq!(listing(&home), Vec::<String>::new());
    assert_eq!(listing(dir.path()), ["home", "p.toml", "push.csv", "work"]);
    // Below the home folder is fine, and so is the current folder.
    let o = run(&format!("{home_s}/res"));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(".");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(work.join("summary.json").is_file());
}
