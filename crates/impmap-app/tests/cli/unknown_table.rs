//! An unknown table is named once, by its own header: `[bogus]` as `bogus`, `[gains.extra]` as
//! `gains.extra`, and an experiment file given to `check` at its first experiment-only table.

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
fn an_experiment_file_given_to_check_names_its_controller_table() {
    fails_at(
        "e.toml",
        EXPERIMENT,
        &["check", "e.toml"],
        "[controller]",
        "`controller`: unknown field `controller`",
    );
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
