//! TOML errors outside any key (issue 24) were located at `<document>`, a key no file has: a
//! syntax error now says so with its line, and a key written twice at the top level is named.

use crate::common;
use common::*;

fn check_text(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("b.toml"), text).unwrap();
    let o = impmap(dir.path(), &["check", "b.toml"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    stderr(&o)
}

#[test]
fn syntax_errors_are_located_by_line_and_duplicates_by_their_key() {
    let err = check_text("foo\n");
    assert!(err.starts_with("error: b.toml:1: TOML syntax: "), "{err}");
    let err = check_text("# a comment\n[robot\n");
    assert!(err.starts_with("error: b.toml:2: TOML syntax: "), "{err}");
    let err = check_text("name = \"x\"\nname = \"y\"\n");
    assert!(err.starts_with("error: b.toml:2: `name`: duplicate key"), "{err}");
    for text in ["foo\n", "= 3\n", "name = \"x\"\nname = \"y\"\n", "[robot\n"] {
        assert!(!check_text(text).contains("<document>"), "{text:?}");
    }
}
