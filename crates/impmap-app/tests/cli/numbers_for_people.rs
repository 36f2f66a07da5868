//! Numbers printed for people (issue 24): `check` said `10.049999999999999 s` (67 steps of
//! 0.15 s), and `map` printed a force of 1e300 N as a 301-digit number in its header. Both are
//! now short: rounded to 12 significant digits where binary arithmetic shows, and in the
//! shortest round-trip form (`1e300`) where a value is huge or tiny.

use crate::common;
use common::*;
use std::path::PathBuf;

#[test]
fn check_rounds_an_end_time_made_of_whole_steps() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(repo.join("scenarios/ur5-pose.toml"))
        .unwrap()
        .replace("\"../robots/", &format!("\"{}/", repo.join("robots").display()))
        .replace("step = 2e-4", "step = 0.15")
        .replace("end_time = 10.0", "end_time = 10.05")
        .replace("output_interval = 0.01", "output_interval = 0.15");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("u.toml"), text).unwrap();
    let o = impmap(dir.path(), &["check", "u.toml", "--allow-unstable"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("with h = 0.15 s to 10.05 s (67 steps)"), "{out}");
    assert!(!out.contains("0499999"), "{out}");
}

#[test]
fn map_prints_a_huge_force_in_a_few_characters() {
    let dir = tempfile::tempdir().unwrap();
    let o = impmap(dir.path(), &["map", "--q1", "0", "--q2", "90", "--fy", "-1e300"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("F = (0, -1e300) N"), "{out}");
    let widest = out.lines().map(|l| l.chars().count()).max().unwrap_or(0);
    assert!(widest < 160, "a line of {widest} characters: {out}");
}

/// An undamped mode of 3e14 rad/s under ode3 at h = 1e-4 s: the refusal advised "choose ode3,
/// ode4 or ode5" (ode3 was chosen; it has a limit, 5.5e-15 s, just a tiny one), printed the
/// per-step growth as a 31-digit number and the run's growth as "inf-fold".
#[test]
fn the_stability_refusal_names_no_chosen_solver_and_no_endless_number() {
    let text = CANONICAL
        .replace("stiffness = [100.0, 100.0]", "stiffness = [1e30, 1e30]")
        .replace("damping = [100.0, 100.0]", "damping = [0.0, 0.0]");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("k.toml"), text).unwrap();
    let o = impmap(dir.path(), &["check", "k.toml"]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let err = stderr(&o);
    assert!(err.contains("beyond the linear stability limit of ode3"), "{err}");
    assert!(!err.contains("choose ode3"), "{err}");
    assert!(!err.contains("inf-fold"), "{err}");
    assert!(err.contains("more than 1e308-fold"), "{err}");
    assert!(err.contains("choose step <= "), "{err}");
    let longest = err
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest < 16, "a number of {longest} characters: {err}");
}
