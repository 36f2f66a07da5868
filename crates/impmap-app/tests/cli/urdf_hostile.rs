//! Hostile URDF files and joint values on the command line: a file nested 15,000 levels deep is
//! refused by every command that reads a URDF (exit 2, the file named) instead of overflowing
//! the stack; huge origins and overflowing axes are refused at their line; joint positions
//! outside the URDF limits and non-finite kinematics exit 2 naming what is wrong; and the
//! singularity measure of `kinematics` and `map` is normalised at a regular default reference
//! (it read about 1e7 on the Panda), while a position task singular at every pose fails `check`.

use crate::common;
use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn robot(name: &str) -> String {
    std::fs::read_to_string(repo().join(format!("robots/{name}/{name}.urdf"))).unwrap()
}

/// `text` with `depth` nested elements before its closing `</robot>`.
fn deepen(text: &str, depth: usize) -> String {
    let end = text.rfind("</robot>").unwrap();
    format!(
        "{}{}{}{}",
        &text[..end],
        "<x>".repeat(depth),
        "</x>".repeat(depth),
        &text[end..]
    )
}

fn json(o: &std::process::Output) -> Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_slice(&o.stdout).expect("JSON on stdout")
}

#[track_caller]
fn exits_2_saying(o: &std::process::Output, words: &[&str]) {
    exits_saying(o, 2, words);
}

/// Exit `code` (not a crash: the stack overflow was 134) with every one of `words` on stderr.
#[track_caller]
fn exits_saying(o: &std::process::Output, code: i32, words: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {err}");
    for w in words {
        assert!(err.contains(w), "`{w}` missing from: {err}");
    }
}

/// A shipped scenario with its URDF replaced by `urdf` (absolute).
fn scenario_with(name: &str, urdf: &Path) -> String {
    let text = std::fs::read_to_string(repo().join("scenarios").join(name)).unwrap();
    let (from, _) = text.split_once("urdf = \"").unwrap();
    let rest = &text[from.len() + 8..];
    let end = rest.find('"').unwrap();
    format!("{from}urdf = \"{}\"{}", urdf.display(), &rest[end + 1..])
}

#[test]
fn a_urdf_nested_15000_deep_is_refused_by_every_command_that_reads_it() {
    let dir = tempfile::tempdir().unwrap();
    let (ur5, panda) = (
        dir.path().join("deep_ur5.urdf"),
        dir.path().join("deep_panda.urdf"),
    );
    std::fs::write(&ur5, deepen(&robot("ur5"), 15_000)).unwrap();
    std::fs::write(&panda, deepen(&robot("panda"), 15_000)).unwrap();
    let said = ["deep_ur5.urdf:", "nested more than 100 levels deep"];
    let u = ur5.to_str().unwrap();
    let q = "0.3,-1.2,1.5,-1.9,-1.5,0.4";
    let o = impmap(
        dir.path(),
        &["kinematics", "--urdf", u, "--tip", "tool0", "--q", q],
    );
    exits_2_saying(&o, &said);
    let o = impmap(
        dir.path(),
        &[
            "map",
            "--urdf",
            u,
            "--tip",
            "tool0",
            "--q",
            q,
            "--mass",
            "1,1,1,1,1,1",
            "--damping",
            "1,1,1,1,1,1",
            "--stiffness",
            "1,1,1,1,1,1",
        ],
    );
    exits_2_saying(&o, &said);
    // The scenario commands refuse the scenario, at its `robot.urdf` key: exit 1, the code of
    // a refused input (2 is for flags).
    std::fs::write(dir.path().join("s.toml"), scenario_with("ur5-pose.toml", &ur5)).unwrap();
    let in_scenario = [
        "s.toml:16: `robot.urdf`",
        "deep_ur5.urdf:",
        "nested more than 100 levels deep",
    ];
    exits_saying(&impmap(dir.path(), &["check", "s.toml"]), 1, &in_scenario);
    exits_saying(
        &impmap(dir.path(), &["simulate", "s.toml", "--out", "out", "-q"]),
        1,
        &in_scenario,
    );
    std::fs::write(
        dir.path().join("e.toml"),
        scenario_with("panda-experiment.toml", &panda),
    )
    .unwrap();
    exits_saying(
        &impmap(dir.path(), &["experiment", "e.toml", "--out", "out", "-q"]),
        1,
        &["deep_panda.urdf:", "nested more than 100 levels deep"],
    );
    assert!(!dir.path().join("out").exists());
}

/// A two-joint arm whose second joint has `j2` inside its element (line 6).
fn two_joint(j2: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="base"/>
  <link name="arm"/>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" {j2}<parent link="arm"/><child link="tip"/></joint>
</robot>
"#
    )
}

fn kinematics_of(dir: &Path, urdf: &str, q: &str) -> std::process::Output {
    std::fs::write(dir.join("arm.urdf"), urdf).unwrap();
    impmap(
        dir,
        &["kinematics", "--urdf", "arm.urdf", "--tip", "tip", "--q", q],
    )
}

#[test]
fn huge_origins_and_overflowing_axes_exit_2_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let o = kinematics_of(
        dir.path(),
        &two_joint(r#"type="revolute"><origin xyz="1e308 1e308 0"/><axis xyz="0 0 1"/>"#),
        "0.1,0.2",
    );
    exits_2_saying(&o, &["arm.urdf:6: joint `j2`: its origin", "1e6 m"]);
    let o = kinematics_of(
        dir.path(),
        &two_joint(r#"type="revolute"><axis xyz="1e308 1e308 0"/>"#),
        "0.1,0.2",
    );
    exits_2_saying(&o, &["arm.urdf:6: joint `j2`: its axis [1e308, 1e308, 0.0]"]);
}

#[test]
fn non_finite_kinematics_exit_2() {
    // Two prismatic joints without limits, each at 1e308 m: p = 2e308 m is infinite.
    let dir = tempfile::tempdir().unwrap();
    let text = two_joint(r#"type="prismatic"><axis xyz="1 0 0"/>"#).replace(
        r#"type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
        r#"type="prismatic"><parent link="base"/><child link="arm"/><axis xyz="1 0 0"/>"#,
    );
    let o = kinematics_of(dir.path(), &text, "1e308,1e308");
    exits_2_saying(&o, &["not finite", "p = [inf"]);
    // 1 m each is an ordinary state.
    std::fs::write(dir.path().join("arm.urdf"), &text).unwrap();
    let v = json(&impmap(
        dir.path(),
        &[
            "kinematics",
            "--urdf",
            "arm.urdf",
            "--tip",
            "tip",
            "--q",
            "1,1",
            "--json",
        ],
    ));
    assert_eq!(v["p"][0].as_f64(), Some(2.0));
}

#[test]
fn joint_positions_outside_the_urdf_limits_exit_2_naming_the_joint() {
    let dir = tempfile::tempdir().unwrap();
    let panda = repo().join("robots/panda/panda.urdf");
    let p = panda.to_str().unwrap();
    let lock = [
        "--lock",
        "panda_finger_joint1=0",
        "--lock",
        "panda_finger_joint2=0",
    ];
    // panda_joint4 lies in [-3.0718, -0.0698]: 0 is outside.
    let q = "0.1,-0.5,0.2,0,0.1,1.6,0.7";
    let mut args = vec!["kinematics", "--urdf", p, "--tip", "panda_hand", "--q", q];
    args.extend(lock);
    exits_2_saying(
        &impmap(dir.path(), &args),
        &["--q: joint `panda_joint4` at 0 rad is outside its URDF limits [-3.0718, -0.0698]"],
    );
    let mut args = vec![
        "map",
        "--urdf",
        p,
        "--tip",
        "panda_hand",
        "--q",
        q,
        "--task",
        "position",
        "--mass",
        "1,1,1",
        "--damping",
        "1,1,1",
        "--stiffness",
        "1,1,1",
    ];
    args.extend(lock);
    exits_2_saying(&impmap(dir.path(), &args), &["joint `panda_joint4`"]);
    // In degrees too (250° = 4.36 rad, beyond panda_joint6's 3.7525 rad).
    let mut args = vec![
        "kinematics",
        "--urdf",
        p,
        "--tip",
        "panda_hand",
        "--q",
        "0,0,0,-90,0,250,0",
        "--unit",
        "deg",
    ];
    args.extend(lock);
    exits_2_saying(
        &impmap(dir.path(), &args),
        &["joint `panda_joint6`", "[-0.0175, 3.7525]"],
    );
}

#[test]
fn the_measure_of_kinematics_and_map_is_normalised_at_a_regular_reference() {
    // It read 1.1e7 on the Panda and 1.4e7 on the xArm: θ = 0, their stretched singular arm,
    // was the reference, and σ_min there is round-off.
    let dir = tempfile::tempdir().unwrap();
    for (urdf, tip, q, lock) in [
        (
            "robots/panda/panda.urdf",
            "panda_hand",
            "0.1,-0.5,0.2,-2.0,0.1,1.6,0.7",
            vec![
                "--lock",
                "panda_finger_joint1=0",
                "--lock",
                "panda_finger_joint2=0",
            ],
        ),
        (
            "robots/xarm7/xarm7.urdf",
            "link_eef",
            "0.1,-0.5,0.2,1.2,0.1,0.6,0.7",
            vec![],
        ),
    ] {
        let u = repo().join(urdf);
        let mut args = vec![
            "kinematics",
            "--urdf",
            u.to_str().unwrap(),
            "--tip",
            tip,
            "--q",
            q,
            "--json",
        ];
        args.extend(lock.iter());
        let v = json(&impmap(dir.path(), &args));
        let m = v["singularity_measure"].as_f64().unwrap();
        assert!(m > 0.05 && m < 20.0, "{urdf}: {m}");
        let reference: Vec<f64> = v["singularity_reference"]
            .as_array()
            .expect("a normalised measure names its reference")
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_ne!(reference, vec![0.0; 7], "{urdf}");
        // At the reference it is 1.
        let r: Vec<String> = reference.iter().map(|x| format!("{x:?}")).collect();
        let r = r.join(",");
        args[6] = &r;
        let v = json(&impmap(dir.path(), &args));
        assert!(
            (v["singularity_measure"].as_f64().unwrap() - 1.0).abs() < 1e-12,
            "{urdf}"
        );
        let mut margs = vec![
            "map",
            "--urdf",
            u.to_str().unwrap(),
            "--tip",
            tip,
            "--q",
            q,
            "--mass",
            "1,1,1,1,1,1",
            "--damping",
            "1,1,1,1,1,1",
            "--stiffness",
            "1,1,1,1,1,1",
            "--json",
        ];
        margs.extend(lock.iter());
        let v = json(&impmap(dir.path(), &margs));
        let mm = v["singularity_measure"].as_f64().unwrap();
        assert_eq!(mm, m, "{urdf}: map and kinematics agree");
    }
}

#[test]
fn a_position_task_singular_at_every_pose_fails_check() {
    // The third joint turns about an axis through the tip: J_v has a round-off column at every
    // pose. `check` passed it; `simulate` then stopped every model at t = 0.
    let dir = tempfile::tempdir().unwrap();
    let urdf = r#"<robot name="a"><link name="b"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="t"/>
  <joint name="j1" type="revolute"><parent link="b"/><child link="l1"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0" rpy="0.3 0.2 0.1"/><axis xyz="1 0 0"/></joint>
  <joint name="jt" type="fixed"><parent link="l3"/><child link="t"/><origin xyz="0.1 0 0"/></joint>
</robot>
"#;
    std::fs::write(dir.path().join("a.urdf"), urdf).unwrap();
    let scenario = r#"name = "zero-column"
[robot]
urdf = "a.urdf"
tip = "t"
[task]
kind = "position"
[equilibrium]
unit = "rad"
joints = [0.2, -0.4, 1.1]
[gains]
mass = [1.0, 1.0, 1.0]
damping = [20.0, 20.0, 20.0]
stiffness = [100.0, 100.0, 100.0]
[[force.segments]]
shape = "sin2"
start = 0.0
duration = 1.0
force = [0.0, 1.0, 0.0]
[simulation]
solver = "ode3"
step = 1e-3
end_time = 2.0
output_interval = 0.01
methods = ["smm", "cct", "ldmm"]
"#;
    std::fs::write(dir.path().join("s.toml"), scenario).unwrap();
    exits_saying(
        &impmap(dir.path(), &["check", "s.toml"]),
        1,
        &[
            "s.toml:9: `equilibrium.joints`: singular configuration",
            "threshold 1.000000e-6",
        ],
    );
}
