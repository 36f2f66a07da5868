//! `impmap kinematics` and `impmap map --urdf` on the shipped robots: the JSON agrees with
//! Pinocchio's golden values, the mappings are the formulas of spec §3 and §8 applied to the
//! printed J, and bad input exits with code 2 and a message that names what is wrong.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn impmap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_impmap"))
        .current_dir(repo())
        .args(args)
        .output()
        .expect("the impmap binary runs")
}

fn json(o: &Output) -> Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("JSON on stdout")
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn mat(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(nums).collect()
}

fn list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",")
}

fn fixture(name: &str) -> Value {
    let p = repo().join(format!("crates/impmap/tests/fixtures/kinematics/{name}.json"));
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(r, s)| {
            assert_eq!(r.len(), s.len());
            r.iter().zip(s).map(|(x, y)| (x - y).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn kinematics_json_matches_pinocchio_for_the_ur5_and_the_panda() {
    for (name, extra) in [
        ("ur5", vec![]),
        (
            "panda",
            vec![
                "--lock",
                "panda_finger_joint1=0",
                "--lock",
                "panda_finger_joint2=0",
            ],
        ),
    ] {
        let fx = fixture(name);
        let st = &fx["states"][5];
        let (q, qd, w) = (
            list(&nums(&st["q"])),
            list(&nums(&st["qd"])),
            list(&nums(&st["wrench"])),
        );
        let mut args = vec![
            "kinematics",
            "--urdf",
            fx["urdf"].as_str().unwrap(),
            "--tip",
            fx["tip"].as_str().unwrap(),
            "--q",
            &q,
            "--qd",
            &qd,
            "--wrench",
            &w,
            "--json",
        ];
        args.extend(extra);
        let v = json(&impmap(&args));
        assert_eq!(v["joint_names"], fx["joint_names"], "{name}");
        assert!(max_diff(&[nums(&v["p"])], &[nums(&st["p"])]) < 1e-12, "{name}: p");
        for key in ["R", "J", "J_dot", "K_g"] {
            let d = max_diff(&mat(&v[key]), &mat(&st[key]));
            assert!(d < 1e-12, "{name}: {key} differs by {d:e}");
        }
        assert!(v["singularity_measure"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn degrees_and_radians_give_the_same_kinematics() {
    let q_rad = [0.3, -1.2, 1.5, -1.9, -1.5, 0.4];
    let q_deg: Vec<f64> = q_rad.iter().map(|v: &f64| v.to_degrees()).collect();
    let base = [
        "kinematics",
        "--urdf",
        "robots/ur5/ur5.urdf",
        "--tip",
        "tool0",
        "--json",
    ];
    let a = json(&impmap(&[&base[..], &["--q", &list(&q_rad)]].concat()));
    let b = json(&impmap(
        &[&base[..], &["--q", &list(&q_deg), "--unit", "deg"]].concat(),
    ));
    assert!(max_diff(&mat(&a["J"]), &mat(&b["J"])) < 1e-14);
    // A reference pose makes the measure 1 there.
    let c = json(&impmap(
        &[&base[..], &["--q", &list(&q_rad), "--q0", &list(&q_rad)]].concat(),
    ));
    assert!((c["singularity_measure"].as_f64().unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn map_applies_the_three_formulas_to_a_pose_task() {
    let q = "0.3,-1.2,1.5,-1.9,-1.5,0.4";
    let v = json(&impmap(&[
        "map",
        "--urdf",
        "robots/ur5/ur5.urdf",
        "--tip",
        "tool0",
        "--q",
        q,
        "--qd",
        "0.2,0,0,0,0,0",
        "--wrench",
        "0,0,-20,0,1,0",
        "--mass",
        "10,10,10,1,1,1",
        "--damping",
        "100,100,100,10,10,10",
        "--stiffness",
        "500,500,500,50,50,50",
        "--json",
    ]));
    let j = mat(&v["jacobian"]);
    let (kx, mx) = (
        [500.0, 500.0, 500.0, 50.0, 50.0, 50.0],
        [10.0, 10.0, 10.0, 1.0, 1.0, 1.0],
    );
    // SMM: K_θ = Jᵀ K_x J; LDMM: K'_θ = Jᵀ K_x; all: M_θ = Jᵀ M_x J.
    let jt_d_j = |d: &[f64; 6]| -> Vec<Vec<f64>> {
        (0..6)
            .map(|a| {
                (0..6)
                    .map(|b| (0..6).map(|r| j[r][a] * d[r] * j[r][b]).sum())
                    .collect()
            })
            .collect()
    };
    let jt_d: Vec<Vec<f64>> = (0..6)
        .map(|a| (0..6).map(|r| j[r][a] * kx[r]).collect())
        .collect();
    let smm = &v["methods"]["SMM"];
    assert!(max_diff(&mat(&smm["stiffness"]), &jt_d_j(&kx)) < 1e-9);
    assert!(max_diff(&mat(&smm["mass"]), &jt_d_j(&mx)) < 1e-12);
    let ldmm = &v["methods"]["LDMM"];
    assert_eq!(ldmm["stiffness_kind"], "quasi");
    assert!(max_diff(&mat(&ldmm["stiffness"]), &jt_d) < 1e-9);
    // CCT adds K_g (non-zero under a load); LDMM adds Jᵀ M_x J̇ (non-zero while moving).
    assert!(max_diff(&mat(&v["methods"]["CCT"]["stiffness"]), &mat(&smm["stiffness"])) > 1e-3);
    assert!(max_diff(&mat(&ldmm["damping"]), &mat(&smm["damping"])) > 1e-3);
}

#[test]
fn bad_input_exits_with_code_2_and_says_what() {
    let ur5 = ["--urdf", "robots/ur5/ur5.urdf", "--tip", "tool0"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--q", "0,1,2"],
            "--q has 3 values; the chain from `world` to `tool0` has 6 moving joints",
        ),
        (
            vec!["--q", "0,0,0,0,0,0", "--lock", "nope=1"],
            "joint `nope`: cannot lock it: no such joint",
        ),
        (vec!["--q", "0,0,0,0,0,0", "--qd", "1,2"], "--qd has 2 values"),
        (vec!["--q", "0,0,0,0,0,x"], "--q: `x` is not a number"),
        (
            vec!["--q", "0,0,0,0,0,0", "--wrench", "1,2,3"],
            "--wrench has 3 values; expected 6",
        ),
        (
            vec!["--q", "0,0,0,0,0,0", "--base", "nolink"],
            "link `nolink`: the base link is not defined",
        ),
    ];
    for (extra, expect) in cases {
        let o = impmap(&[&["kinematics"][..], &ur5[..], &extra[..]].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(expect), "{extra:?}: {err}");
    }
    let o = impmap(&[
        "kinematics",
        "--urdf",
        "robots/ur5/ur5.urdf",
        "--tip",
        "wrong",
        "--q",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr)
        .contains("robots/ur5/ur5.urdf: link `wrong`: the tip link is not defined"));
    let o = impmap(&[
        "map",
        "--urdf",
        "robots/ur5/ur5.urdf",
        "--tip",
        "tool0",
        "--q",
        "0.3,-1.2,1.5,-1.9,-1.5,0.4",
        "--mass",
        "10,10,10,1,1,1",
        "--damping",
        "1,1,1,1,1,1",
        "--stiffness",
        "1,1,1,1,1,-1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--stiffness: gain `stiffness` is indefinite"));
    let bad = Path::new("crates/impmap/tests/fixtures/bad_urdf/zero_axis.urdf");
    let o = impmap(&[
        "kinematics",
        "--urdf",
        bad.to_str().unwrap(),
        "--tip",
        "tool",
        "--q",
        "0,0,0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("zero_axis.urdf:12: joint `j2`"));
}

#[test]
fn the_planar_map_takes_one_explicit_unit_for_angles_and_rates() {
    let base = json(&impmap(&[
        "map", "--q1", "30", "--q2", "80", "--qd1", "0.5", "--qd2", "-0.2", "--json",
    ]));
    let (q1, q2) = (30f64.to_radians(), 80f64.to_radians());
    let rad = json(&impmap(&[
        "map",
        "--q1",
        &format!("{q1:?}"),
        "--q2",
        &format!("{q2:?}"),
        "--qd1",
        "0.5",
        "--qd2",
        "-0.2",
        "--unit",
        "rad",
        "--json",
    ]));
    let deg = json(&impmap(&[
        "map",
        "--q1",
        "30",
        "--q2",
        "80",
        "--qd1",
        &format!("{:?}", 0.5f64.to_degrees()),
        "--qd2",
        &format!("{:?}", (-0.2f64).to_degrees()),
        "--unit",
        "deg",
        "--json",
    ]));
    for other in [&rad, &deg] {
        for m in ["SMM", "CCT", "LDMM"] {
            for key in ["mass", "damping", "stiffness"] {
                let d = max_diff(&mat(&base["models"][m][key]), &mat(&other["models"][m][key]));
                assert!(d < 1e-12, "{m}.{key}: {d:e}");
            }
        }
    }
    // LDMM's damping depends on θ̇: a wrong rate unit would show here.
    let slow = json(&impmap(&[
        "map", "--q1", "30", "--q2", "80", "--qd1", "0.5", "--qd2", "-0.2", "--unit", "deg", "--json",
    ]));
    assert!(
        max_diff(
            &mat(&base["models"]["LDMM"]["damping"]),
            &mat(&slow["models"]["LDMM"]["damping"])
        ) > 1e-3
    );
}
