//! Messages that name what to do: a missing equilibrium unit lists the valid units, an `--out`
//! that is a file says so (and leaves the file alone), and a replay log too short to replay is
//! located at its data row, not at the header; rows after `#` comment lines are located at
//! their own line.

use crate::common;
use common::*;

#[test]
fn a_missing_unit_lists_the_valid_units() {
    let text = replace_line(CANONICAL, "unit =", "");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "[equilibrium]",
        "`equilibrium.unit`: missing field `unit`; expected \"deg\" or \"rad\"",
    );
    let text = replace_line(EXPERIMENT, "unit =", "");
    fails_at(
        "e.toml",
        &text,
        &["experiment", "e.toml", "--out", "o"],
        "[equilibrium]",
        "`equilibrium.unit`: missing field `unit`; expected \"deg\" or \"rad\"",
    );
}

#[test]
fn an_out_that_is_a_file_is_named_and_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("push.csv"),
        include_str!("../../../../scenarios/example-push.csv"),
    )
    .unwrap();
    std::fs::write(dir.path().join("p.toml"), CANONICAL).unwrap();
    for args in [
        &["paper"][..],
        &["simulate", "p.toml"],
        &["experiment"],
        &["replay", "push.csv"],
    ] {
        std::fs::write(dir.path().join("f.txt"), "mine").unwrap();
        let mut a = args.to_vec();
        a.extend(["--out", "f.txt"]);
        let o = impmap(dir.path(), &a);
        assert!(!o.status.success(), "{args:?}: accepted");
        assert!(
            stderr(&o).contains("error: f.txt: is a file, not a folder"),
            "{args:?}: {}",
            stderr(&o)
        );
        assert_eq!(std::fs::read_to_string(dir.path().join("f.txt")).unwrap(), "mine");
        assert_eq!(listing(dir.path()), ["f.txt", "p.toml", "push.csv"], "{args:?}");
    }
}

#[test]
fn a_log_too_short_to_replay_is_located_at_its_last_row() {
    for (text, line) in [
        ("t,Fx,Fy\n# one sample\n0.5,1,2\n", 3),
        ("t,Fx,Fy\n0.5,1,2\n\n0.5001,1,2\n", 4),
    ] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("log.csv"), text).unwrap();
        let o = impmap(dir.path(), &["replay", "log.csv", "--out", "o"]);
        assert!(!o.status.success(), "{text:?}: accepted");
        let want = format!("error: log.csv:{line}: the log spans");
        assert!(stderr(&o).contains(&want), "expected {want:?} in {}", stderr(&o));
        assert!(!dir.path().join("o").exists());
    }
}

#[test]
fn a_bad_row_after_comment_lines_is_located_at_its_own_line() {
    for (text, line) in [
        ("t,Fx,Fy\n# c\n\n0,1,2\n# c\n0.5,1\n", 6),
        ("t,Fx,Fy\r\n# c\r\n0,1,2\r\n0.5,1,x\r\n", 4),
        ("t,Fx,Fy\n# c\n0,1,2\n# c\n0.5,1,x", 5),
    ] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("log.csv"), text).unwrap();
        let o = impmap(dir.path(), &["replay", "log.csv", "--out", "o"]);
        assert!(!o.status.success(), "{text:?}: accepted");
        let want = format!("error: log.csv:{line}: ");
        assert!(stderr(&o).contains(&want), "expected {want:?} in {}", stderr(&o));
    }
}

/// Extreme values are quoted in shortest form: Rust would print `1e-300` as a 300-digit
/// decimal.
#[test]
fn extreme_values_in_messages_stay_short() {
    let t = replace_line(CANONICAL, "step =", "step = 1e-299");
    let t = replace_line(&t, "end_time =", "end_time = 1e-300");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("x.toml"), &t).unwrap();
    let o = impmap(dir.path(), &["check", "x.toml"]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("h = 1e-299 s is larger than end_time = 1e-300 s"),
        "{err}"
    );
    assert!(err.len() < 300, "{} bytes: {err}", err.len());
}
