//! Long runs are not silent: on a terminal (here a pseudo-terminal from `script`) `paper`,
//! `experiment` and `replay` show a progress bar with steps, rate, elapsed time and ETA;
//! `--quiet` and a pipe show none; `check` prints the estimated run time from the step count.

use crate::common;
use common::*;

/// Runs `impmap args` under a pseudo-terminal; `None` when `script` is not installed.
fn on_a_terminal(dir: &std::path::Path, args: &str) -> Option<String> {
    let o = std::process::Command::new("script")
        .current_dir(dir)
        .args([
            "-qec",
            &format!("{} {args}", env!("CARGO_BIN_EXE_impmap")),
            "/dev/null",
        ])
        .output()
        .ok()?;
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    Some(String::from_utf8_lossy(&o.stdout).replace('\r', "\n"))
}

#[test]
fn a_terminal_gets_a_progress_bar_and_pipes_do_not() {
    let dir = tempfile::tempdir().unwrap();
    let Some(shown) = on_a_terminal(dir.path(), "paper --out a") else {
        eprintln!("skipped: `script` is not installed");
        return;
    };
    assert!(
        shown.contains("ETA") && shown.contains("steps") && shown.contains("/200,000"),
        "{shown}"
    );
    let quiet = on_a_terminal(dir.path(), "paper --out b --quiet").unwrap();
    assert!(!quiet.contains("ETA"), "{quiet}");
    let piped = impmap(dir.path(), &["paper", "--out", "c"]);
    assert!(piped.status.success());
    assert!(!stderr(&piped).contains("ETA") && !stdout(&piped).contains("ETA"));
}

#[test]
fn check_estimates_the_run_time() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("c.toml"), CANONICAL).unwrap();
    let o = impmap(dir.path(), &["check", "c.toml"]);
    assert!(o.status.success());
    assert!(
        stdout(&o).contains("estimated run time ≈ 0.08 s (200000 steps × 4 models)"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn experiment_and_replay_show_the_bar_too() {
    let dir = tempfile::tempdir().unwrap();
    let Some(shown) = on_a_terminal(dir.path(), "experiment --out e") else {
        eprintln!("skipped: `script` is not installed");
        return;
    };
    // The paper experiment: three methods of 20 s at 1 kHz, counted together.
    assert!(shown.contains("ETA") && shown.contains("/60,000"), "{shown}");
    let quiet = on_a_terminal(dir.path(), "experiment --out f --quiet").unwrap();
    assert!(!quiet.contains("ETA"), "{quiet}");
    let log = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/example-push.csv");
    let shown = on_a_terminal(dir.path(), &format!("replay {} --out r", log.display())).unwrap();
    assert!(shown.contains("ETA") && shown.contains("steps"), "{shown}");
    let quiet = on_a_terminal(dir.path(), &format!("replay {} --out s --quiet", log.display())).unwrap();
    assert!(!quiet.contains("ETA"), "{quiet}");
    // And the outputs are the same with or without the bar.
    for (a, b) in [("e", "f"), ("r", "s")] {
        for name in ["timeseries.csv", "commands.csv"] {
            let (pa, pb) = (dir.path().join(a).join(name), dir.path().join(b).join(name));
            if pa.exists() {
                assert_eq!(
                    std::fs::read(pa).unwrap(),
                    std::fs::read(pb).unwrap(),
                    "{a}/{name}"
                );
            }
        }
    }
}
