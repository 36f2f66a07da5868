//! A reference whose rotation error reaches π (issue 24): a 1000 N·m twist on the UR5 drives
//! `log(R_CIC R₀ᵀ)` through π, the log map's cut locus, where the rotation vector jumps from
//! `π u` to `−π u` and rotation errors stop being exact (LDMM's grew from 1e-13 to 1e-2 rad
//! and was still "ok"). The run now says when, in the summary, the table and a warning; and
//! `timeseries.csv`'s rotation columns, which jumped by 2π at the cut, are written unwrapped.

use crate::common;
use common::*;
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn ur5(edit: impl Fn(String) -> String) -> String {
    edit(
        std::fs::read_to_string(repo().join("scenarios/ur5-pose.toml"))
            .unwrap()
            .replace("\"../robots/", &format!("\"{}/", repo().join("robots").display())),
    )
}

/// Runs the UR5 under a 1000 N·m twist about z from t = 5 s to 6 s; returns the folder, the
/// output and the summary.
fn twisted() -> (tempfile::TempDir, std::process::Output, serde_json::Value) {
    let text = ur5(|t| {
        t.replace("moment = [3.0, 0.0, 3.0]", "moment = [0.0, 0.0, 1000.0]")
            .replace("end_time = 10.0", "end_time = 6.0")
            .replace("output_interval = 0.01", "output_interval = 0.002")
    });
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("twist.toml"), &text).unwrap();
    let o = impmap(dir.path(), &["simulate", "twist.toml", "--out", "res"]);
    let s = summary(&dir.path().join("res"));
    (dir, o, s)
}

#[test]
fn a_reference_rotated_through_pi_is_reported_with_a_warning() {
    let (_dir, o, s) = twisted();
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    let at = s["cic"]["rotation_reached_pi_at"]
        .as_f64()
        .unwrap_or_else(|| panic!("rotation_reached_pi_at: {}", s["cic"]));
    assert!(at > 5.0 && at < 6.0, "the twist starts at 5 s: {at}");
    assert!(
        stderr(&o).contains(&format!(
            "warning: the CIC reference's rotation error reached π at t = {at:.4} s"
        )),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).contains("cut locus of the log map"), "{}", stdout(&o));
}

/// The rotation columns of `timeseries.csv` are `log(R)^∨`, which jumps from `π u` to `−π u`
/// where the rotation passes π; they are written unwrapped, so they stay continuous and their
/// norm passes π instead.
#[test]
fn the_rotation_columns_stay_continuous_through_the_cut_locus() {
    let (dir, o, _s) = twisted();
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    let mut rdr = csv::Reader::from_path(dir.path().join("res/timeseries.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (t, rx, ry, rz) = (col("t"), col("cic_rx"), col("cic_ry"), col("cic_rz"));
    let n = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let mut prev: Option<[f64; 3]> = None;
    let (mut widest_step, mut largest) = (0.0_f64, 0.0_f64);
    for row in rdr.records() {
        let row = row.unwrap();
        let v = |i: usize| row[i].parse::<f64>().unwrap();
        // Until 5.6 s the twist turns the reference less than 0.3 rad per 2 ms row.
        if v(t) > 5.6 {
            break;
        }
        let r = [v(rx), v(ry), v(rz)];
        if let Some(p) = prev {
            widest_step = widest_step.max(n([r[0] - p[0], r[1] - p[1], r[2] - p[2]]));
        }
        largest = largest.max(n(r));
        prev = Some(r);
    }
    assert!(
        widest_step < 1.0,
        "the columns jump by {widest_step} rad between two rows"
    );
    assert!(largest > std::f64::consts::PI, "the rotation passed π: {largest}");
}

#[test]
fn the_shipped_pose_scenario_stays_below_pi_and_says_nothing() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        ur5(|t| t.replace("end_time = 10.0", "end_time = 8.0")),
    )
    .unwrap();
    let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "res"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = summary(&dir.path().join("res"));
    assert!(s["cic"].get("rotation_reached_pi_at").is_none(), "{}", s["cic"]);
    assert!(!stderr(&o).contains("reached π"), "{}", stderr(&o));
}
