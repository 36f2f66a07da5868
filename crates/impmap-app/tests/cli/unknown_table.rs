//! An unknown table is named once, by its own header: `[bogus]` as `bogus`, `[gains.extra]` as
//! `gains.extra`; `check` tells experiment files and force logs from scenarios and checks each
//! as what it is.

use crate::common;
use common::*;

#[test]
fn an_unknown_top_level_table_is_named_once() {
    let text = format!("{CANONICAL}\n[bogus]\nx = 1\n");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "[bogus]",
        "`bogus`: unknown field `bogus`",
    );
}

#[test]
fn an_unknown_array_of_tables_is_named_once() {
    let text = format!("{CANONICAL}\n[[bogus]]\nx = 1\n");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "[[bogus]]",
        "`bogus`: unknown field `bogus`",
    );
}

#[test]
fn an_unknown_sub_table_is_named_by_its_dotted_header() {
    let text = format!("{CANONICAL}\n[gains.extra]\nx = 1\n");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "[gains.extra]",
        "`gains.extra`: unknown field `extra`",
    );
    let text = format!("{CANONICAL}\n[bogus.sub]\nx = 1\n");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "[bogus.sub]",
        "`bogus`: unknown field `bogus`",
    );
}

#[test]
fn check_tells_experiment_files_and_force_logs_from_scenarios() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("e.toml"), EXPERIMENT).unwrap();
    let o = impmap(dir.path(), &["check", "e.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).starts_with("OK: e.toml: experiment `paper-experiment`"),
        "{}",
        stdout(&o)
    );
    // A bad experiment file is checked as one: its own key is named.
    let bad = replace_line(EXPERIMENT, "substeps", "substeps = 0");
    fails_at(
        "e.toml",
        &bad,
        &["check", "e.toml"],
        "substeps = 0",
        "`controller.substeps`: 0 is not in 1..=1000",
    );
    // A force log, by extension or by header.
    std::fs::write(dir.path().join("f.csv"), "t,Fx,Fy\n0,0,0\n0.5,1,-2\n1,0,0\n").unwrap();
    let o = impmap(dir.path(), &["check", "f.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("a force log (t,Fx,Fy) of 3 samples over 1.000000 s"),
        "{}",
        stdout(&o)
    );
    std::fs::write(dir.path().join("g.log"), "t,Fx,Fy\n0,0,0\n1,x,0\n").unwrap();
    let o = impmap(dir.path(), &["check", "g.log"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("g.log:3"), "{}", stderr(&o));
}

#[test]
fn an_unknown_key_inside_a_known_table_keeps_its_table() {
    let text = replace_line(CANONICAL, "[gains]", "[gains]\ncolour = 1");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "colour = 1",
        "`gains.colour`: unknown field `colour`",
    );
}
