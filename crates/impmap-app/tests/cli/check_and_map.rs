//! `impmap check`, `impmap map` and the `--help` of every command.

use crate::common;
use common::*;

#[test]
fn check_accepts_the_shipped_scenario_and_summarises_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("p.toml"), CANONICAL).unwrap();
    let o = impmap(dir.path(), &["check", "p.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("OK: p.toml"), "{out}");
    for w in [
        "paper-simulation",
        "200000 steps",
        "ode3",
        "SMM, CCT, LDMM",
        "2 force segment",
    ] {
        assert!(out.contains(w), "{w} not in {out}");
    }
    // check writes nothing.
    let entries: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(entries.len(), 1);
}

/// The planar 2R Jacobian at (θ1, θ2), by hand.
fn jacobian(l1: f64, l2: f64, q1: f64, q2: f64) -> [[f64; 2]; 2] {
    let (s1, c1, s12, c12) = (q1.sin(), q1.cos(), (q1 + q2).sin(), (q1 + q2).cos());
    [[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]]
}

/// Jᵀ A J for a 2×2 `a`.
fn congruence(j: &[[f64; 2]; 2], a: &[[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let mut out = [[0.0; 2]; 2];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            for k in 0..2 {
                for l in 0..2 {
                    *v += j[k][r] * a[k][l] * j[l][c];
                }
            }
        }
    }
    out
}

fn matrix(v: &serde_json::Value) -> [[f64; 2]; 2] {
    let e = |r: usize, c: usize| v[r][c].as_f64().unwrap();
    [[e(0, 0), e(0, 1)], [e(1, 0), e(1, 1)]]
}

fn close(a: &[[f64; 2]; 2], b: &[[f64; 2]; 2], tol: f64) -> bool {
    (0..2).all(|r| (0..2).all(|c| (a[r][c] - b[r][c]).abs() <= tol))
}

#[test]
fn map_json_matches_hand_computed_congruences_at_the_paper_pose() {
    let dir = tempfile::tempdir().unwrap();
    let o = impmap(dir.path(), &["map", "--q1", "0", "--q2", "90", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let j = jacobian(0.4, 0.3, 0.0, std::f64::consts::FRAC_PI_2);
    // J = [[-0.3, -0.3], [0.4, 0]]: M_θ = Jᵀ diag(10, 10) J = [[2.5, 0.9], [0.9, 0.9]].
    let m = congruence(&j, &[[10.0, 0.0], [0.0, 10.0]]);
    assert!(close(&m, &[[2.5, 0.9], [0.9, 0.9]], 1e-12));
    let k = congruence(&j, &[[100.0, 0.0], [0.0, 100.0]]);
    for method in ["SMM", "CCT", "LDMM"] {
        let e = &v["methods"][method];
        assert!(
            close(&matrix(&e["mass"]), &m, 1e-12),
            "{method} mass {}",
            e["mass"]
        );
        // At rest (θ̇ = 0) LDMM's extra damping Jᵀ M_x J̇ vanishes: all equal Jᵀ D_x J.
        assert!(close(&matrix(&e["damping"]), &k, 1e-12), "{method} damping");
    }
    // Zero force: CCT's K_g vanishes, so SMM and CCT agree; LDMM gives K'_θ = Jᵀ K_x.
    assert!(close(&matrix(&v["methods"]["SMM"]["stiffness"]), &k, 1e-12));
    assert!(close(&matrix(&v["methods"]["CCT"]["stiffness"]), &k, 1e-12));
    let jt_k = [
        [100.0 * j[0][0], 100.0 * j[1][0]],
        [100.0 * j[0][1], 100.0 * j[1][1]],
    ];
    assert!(close(&matrix(&v["methods"]["LDMM"]["stiffness"]), &jt_k, 1e-12));
    assert_eq!(v["methods"]["LDMM"]["stiffness_kind"], "quasi");
    assert_eq!(v["methods"]["SMM"]["stiffness_kind"], "joint");
    assert!((v["singularity_measure"].as_f64().unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn map_with_force_and_velocity_differs_where_the_methods_differ() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "map", "--q1", "-30", "--q2", "60", "--qd1", "0.5", "--qd2", "0.7", "--fx", "5", "--fy", "-20",
        "--json",
    ];
    let o = impmap(dir.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let (q1, q2) = ((-30f64).to_radians(), 60f64.to_radians());
    let j = jacobian(0.4, 0.3, q1, q2);
    let k = congruence(&j, &[[100.0, 0.0], [0.0, 100.0]]);
    assert!(close(&matrix(&v["methods"]["SMM"]["stiffness"]), &k, 1e-10));
    // CCT adds K_g = ∂(JᵀF)/∂θ; by hand for the 2R arm, with F = (fx, fy):
    // K_g = [[-(fx (l1 c1 + l2 c12) + fy (l1 s1 + l2 s12)), -(fx l2 c12 + fy l2 s12)],
    //        [-(fx l2 c12 + fy l2 s12),                     -(fx l2 c12 + fy l2 s12)]].
    let (fx, fy) = (5.0, -20.0);
    let (l1, l2) = (0.4, 0.3);
    let (s1, c1, s12, c12) = (q1.sin(), q1.cos(), (q1 + q2).sin(), (q1 + q2).cos());
    let a = -(fx * (l1 * c1 + l2 * c12) + fy * (l1 * s1 + l2 * s12));
    let b = -(fx * l2 * c12 + fy * l2 * s12);
    let cct = [[k[0][0] + a, k[0][1] + b], [k[1][0] + b, k[1][1] + b]];
    assert!(
        close(&matrix(&v["methods"]["CCT"]["stiffness"]), &cct, 1e-10),
        "{}",
        v["methods"]["CCT"]
    );
    // LDMM's damping is not symmetric when the arm moves: with M_x = 10 I, the antisymmetric
    // part is that of 10 JᵀJ̇, and for the 2R arm by hand
    // (JᵀJ̇)₁₂ − (JᵀJ̇)₂₁ = −l1 l2 sin θ2 (2 θ̇1 + θ̇2).
    let d = matrix(&v["methods"]["LDMM"]["damping"]);
    let want = -10.0 * l1 * l2 * q2.sin() * (2.0 * 0.5 + 0.7);
    assert!(
        (d[0][1] - d[1][0] - want).abs() < 1e-10,
        "{d:?}, want D12 - D21 = {want}"
    );
    let ds = matrix(&v["methods"]["SMM"]["damping"]);
    assert!((ds[0][1] - ds[1][0]).abs() < 1e-12);
}

#[test]
fn map_table_names_every_method_and_matrix() {
    let dir = tempfile::tempdir().unwrap();
    let o = impmap(dir.path(), &["map", "--q1", "0", "--q2", "90"]);
    assert!(o.status.success());
    let out = stdout(&o);
    for w in [
        "SMM", "CCT", "LDMM", "M_θ", "D_θ", "K_θ", "K'_θ", "2.50000", "0.900000",
    ] {
        assert!(out.contains(w), "{w} not in {out}");
    }
    // Small gains keep six significant digits instead of printing as 0.000000.
    let t = CANONICAL
        .replace("mass = [10.0, 10.0]", "mass = [1e-7, 1e-7]")
        .replace("damping = [100.0, 100.0]", "damping = [1e-6, 1e-6]");
    std::fs::write(dir.path().join("small.toml"), t).unwrap();
    let o = impmap(
        dir.path(),
        &["map", "--q1", "0", "--q2", "90", "--scenario", "small.toml"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("2.50000e-8") && out.contains("9.00000e-8") && !out.contains("0.000000"),
        "{out}"
    );
}

#[test]
fn map_uses_the_gains_of_a_given_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let text = replace_line(CANONICAL, "mass =", "mass = [[20.0, 5.0], [5.0, 10.0]]");
    std::fs::write(dir.path().join("g.toml"), text).unwrap();
    let o = impmap(
        dir.path(),
        &["map", "--q1", "0", "--q2", "90", "--scenario", "g.toml", "--json"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let j = jacobian(0.4, 0.3, 0.0, std::f64::consts::FRAC_PI_2);
    let m = congruence(&j, &[[20.0, 5.0], [5.0, 10.0]]);
    assert!(close(&matrix(&v["methods"]["SMM"]["mass"]), &m, 1e-12));
}

#[test]
fn map_rejects_a_bad_scenario_with_its_location() {
    let text = replace_line(CANONICAL, "kind =", "kind = \"delta\"");
    fails_at(
        "b.toml",
        &text,
        &["map", "--q1", "0", "--q2", "90", "--scenario", "b.toml"],
        "kind = \"delta\"",
        "`robot.kind`",
    );
}

#[test]
fn every_command_has_help() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &[&str]); 5] = [
        (&["--help"], &["paper", "simulate", "check", "map"]),
        (&["paper", "--help"], &["--out"]),
        (&["simulate", "--help"], &["<FILE>", "--out"]),
        (&["check", "--help"], &["<FILE>"]),
        (
            &["map", "--help"],
            &[
                "--q1",
                "--q2",
                "--qd1",
                "--qd2",
                "--fx",
                "--fy",
                "--scenario",
                "--json",
            ],
        ),
    ];
    for (args, words) in cases {
        let o = impmap(dir.path(), args);
        assert!(o.status.success(), "{args:?}");
        let out = stdout(&o);
        for w in words {
            assert!(out.contains(w), "{args:?}: {w} not in {out}");
        }
    }
    // A bad flag is a usage error with a non-zero exit.
    let o = impmap(dir.path(), &["map", "--q1", "zero", "--q2", "90"]);
    assert!(!o.status.success());
}
