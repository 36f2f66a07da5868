//! What would fail only after a whole run fails before it: an output folder that cannot be
//! created is reported before a long integration, and a `name` with a control character or more than 255 bytes is refused by
//! `check` and `simulate` alike, naming line and key.

use crate::common;
use common::*;

/// The canonical scenario stretched to 5e7 steps (5000 s at h = 1e-4 s), a run of tens of
/// seconds: a failure that comes back at once cannot have come after it.
fn long_run() -> String {
    let t = replace_line(&first_pulse_only(CANONICAL), "end_time =", "end_time = 5000.0");
    replace_line(&t, "output_interval =", "output_interval = 10.0")
}

#[test]
fn an_unwritable_output_folder_fails_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("long.toml"), long_run()).unwrap();
    std::fs::write(dir.path().join("plain-file"), "not a folder").unwrap();
    let started = std::time::Instant::now();
    let o = impmap(dir.path(), &["simulate", "long.toml", "--out", "plain-file/res"]);
    let took = started.elapsed();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("plain-file"), "{}", stderr(&o));
    assert!(stdout(&o).is_empty(), "{}", stdout(&o));
    // The run itself takes over 15 s on these machines; refusing first takes milliseconds.
    assert!(
        took.as_secs_f64() < 5.0,
        "the run happened before the error: {took:?}"
    );
}

#[test]
fn unsafe_names_are_refused_by_check_and_simulate() {
    for (name, says) in [
        ("a\\u0000b", "control character"),
        ("two\\nlines", "control character"),
        (&"x".repeat(300), "300 bytes"),
    ] {
        let line = format!("name = \"{name}\"");
        let t = replace_line(CANONICAL, "name =", &line);
        for args in [
            &["check", "n.toml"][..],
            &["simulate", "n.toml", "--out", "res"][..],
        ] {
            fails_at("n.toml", &t, args, &line, "`name`: ");
            let dir = tempfile::tempdir().unwrap();
            std::fs::write(dir.path().join("n.toml"), &t).unwrap();
            let o = impmap(dir.path(), args);
            assert!(stderr(&o).contains(says), "{name:?}: {}", stderr(&o));
        }
    }
}
