//! The catalogue of refused URDF files (`tests/fixtures/bad_urdf/`): each is refused with a
//! message naming the file, the joint or link, and the line where it can be located. Also the
//! refusals that depend on the selection: an unknown base or tip, a tip not downstream of the
//! base, an unknown locked joint, and reading a file that does not exist.

use impmap::robot::{chain_from_urdf_file, ChainSelection, UrdfError};
use std::path::PathBuf;

fn bad(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/bad_urdf")
        .join(name)
}

fn refuse(file: &str, sel: &ChainSelection) -> UrdfError {
    match chain_from_urdf_file(&bad(file), sel) {
        Err(e) => e,
        Ok(spec) => panic!("{file} accepted: {} joints", spec.dof()),
    }
}

fn tool() -> ChainSelection {
    ChainSelection::to_tip("tool")
}

#[track_caller]
fn expect(e: &UrdfError, file: &str, line: Option<usize>, element: Option<&str>, words: &[&str]) {
    let msg = e.to_string();
    assert!(e.file.ends_with(file), "{msg}");
    assert!(msg.starts_with(&e.file), "{msg}");
    assert_eq!(e.line, line, "{msg}");
    assert_eq!(e.element.as_deref(), element, "{msg}");
    for w in words {
        assert!(msg.contains(w), "`{w}` missing from: {msg}");
    }
}

#[test]
fn floating_and_planar_joints_inside_the_chain() {
    let e = refuse("floating_joint.urdf", &tool());
    expect(
        &e,
        "floating_joint.urdf",
        Some(12),
        Some("joint `j2`"),
        &["floating joint cannot be part of a serial chain"],
    );
    let e = refuse("planar_joint.urdf", &tool());
    expect(
        &e,
        "planar_joint.urdf",
        Some(13),
        Some("joint `j2`"),
        &["planar joint"],
    );
}

#[test]
fn a_zero_axis_and_a_nan_origin() {
    let e = refuse("zero_axis.urdf", &tool());
    expect(
        &e,
        "zero_axis.urdf",
        Some(12),
        Some("joint `j2`"),
        &["axis [0.0, 0.0, 0.0] is zero"],
    );
    let e = refuse("nan_origin.urdf", &tool());
    expect(
        &e,
        "nan_origin.urdf",
        Some(12),
        Some("joint `j2`"),
        &["origin", "not finite"],
    );
}

#[test]
fn a_missing_parent_link() {
    let e = refuse("missing_parent.urdf", &tool());
    expect(
        &e,
        "missing_parent.urdf",
        Some(12),
        Some("joint `j2`"),
        &["parent link `ghost_link` is not defined"],
    );
}

#[test]
fn a_mimic_joint_must_be_locked_and_then_is_accepted() {
    let e = refuse("mimic_on_chain.urdf", &tool());
    expect(
        &e,
        "mimic_on_chain.urdf",
        Some(20),
        Some("joint `joint3`"),
        &["mimics joint `joint2`", "--lock joint3="],
    );
    let sel = ChainSelection {
        lock: vec![("joint3".into(), 0.25)],
        ..tool()
    };
    let spec = chain_from_urdf_file(&bad("mimic_on_chain.urdf"), &sel).unwrap();
    assert_eq!(spec.dof(), 2);
    assert_eq!(spec.locked, vec![("joint3".to_string(), 0.25)]);
}

#[test]
fn malformed_xml() {
    let e = refuse("xml_syntax_error.urdf", &tool());
    expect(&e, "xml_syntax_error.urdf", e.line, None, &["not a valid URDF"]);
}

#[test]
fn more_joints_than_supported() {
    let e = refuse("too_many_joints.urdf", &tool());
    expect(
        &e,
        "too_many_joints.urdf",
        None,
        None,
        &["9 moving joints", "at most 7"],
    );
    // Locking two of them makes it a 7-joint chain.
    let sel = ChainSelection {
        lock: vec![("j1".into(), 0.0), ("j9".into(), 0.1)],
        ..tool()
    };
    assert_eq!(
        chain_from_urdf_file(&bad("too_many_joints.urdf"), &sel)
            .unwrap()
            .dof(),
        7
    );
}

#[test]
fn unknown_links_and_joints_and_a_tip_upstream_of_the_base() {
    let e = refuse("good_mixed.urdf", &ChainSelection::to_tip("nope"));
    expect(
        &e,
        "good_mixed.urdf",
        None,
        Some("link `nope`"),
        &["tip link is not defined", "its links:"],
    );
    let sel = ChainSelection {
        base: Some("nobase".into()),
        ..tool()
    };
    let e = refuse("good_mixed.urdf", &sel);
    expect(
        &e,
        "good_mixed.urdf",
        None,
        Some("link `nobase`"),
        &["base link is not defined"],
    );
    let sel = ChainSelection {
        lock: vec![("j99".into(), 0.0)],
        ..tool()
    };
    let e = refuse("good_mixed.urdf", &sel);
    expect(
        &e,
        "good_mixed.urdf",
        None,
        Some("joint `j99`"),
        &["no such joint", "its joints:"],
    );
    // The base is downstream of the tip: walking up from `base` never meets `tool`.
    let sel = ChainSelection {
        base: Some("tool".into()),
        tip: "base".into(),
        lock: vec![],
    };
    let e = refuse("good_mixed.urdf", &sel);
    assert!(
        e.to_string().contains("not downstream of the base link `tool`"),
        "{e}"
    );
    let sel = ChainSelection {
        lock: vec![("j1".into(), f64::NAN)],
        ..tool()
    };
    assert!(refuse("good_mixed.urdf", &sel).to_string().contains("not finite"));
}

#[test]
fn a_file_that_does_not_exist() {
    let e = refuse("no_such_file.urdf", &tool());
    assert!(e.to_string().contains("cannot read the URDF file"), "{e}");
}

fn two_link(inertial: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="base"/>
  <link name="arm">
    {inertial}
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="jt" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
</robot>"#
    )
}

#[test]
fn negative_masses_and_indefinite_inertia_tensors_are_refused_at_their_link() {
    use impmap::robot::chain_from_urdf_str;
    let sel = ChainSelection::to_tip("tip");
    let neg = two_link(
        r#"<inertial><mass value="-1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>"#,
    );
    let e = chain_from_urdf_str(&neg, "neg.urdf", &sel).unwrap_err();
    expect(
        &e,
        "neg.urdf",
        Some(3),
        Some("link `arm`"),
        &["mass -1 must be finite and >= 0"],
    );
    let indefinite = two_link(
        r#"<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="2" ixz="0" iyz="0"/></inertial>"#,
    );
    let e = chain_from_urdf_str(&indefinite, "ind.urdf", &sel).unwrap_err();
    expect(
        &e,
        "ind.urdf",
        Some(3),
        Some("link `arm`"),
        &["inertia tensor", "not positive semi-definite"],
    );
    let ok = two_link(
        r#"<inertial><origin xyz="0.25 0 0"/><mass value="2"/><inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>"#,
    );
    let spec = chain_from_urdf_str(&ok, "ok.urdf", &sel).unwrap();
    assert_eq!(spec.bodies.len(), 1);
    assert_eq!(spec.bodies[0].mass, 2.0);
    assert!((spec.bodies[0].com - impmap::Vector::<3>::new(0.25, 0.0, 0.0)).norm() < 1e-15);
}

#[test]
fn joints_that_form_a_loop_are_refused_not_followed_forever() {
    use impmap::robot::chain_from_urdf_str;
    // Found by fuzzing: `a → b → a` has no root, and a walk up from the tip never ends.
    let text = r#"<robot name="r"><link name="a"/><link name="b"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="a"/><axis xyz="0 0 1"/></joint>
  <joint name="j3" type="fixed"><parent link="b"/><child link="tool"/></joint>
</robot>"#;
    for base in [None, Some("a".to_string()), Some("nolink".to_string())] {
        let sel = ChainSelection {
            base: base.clone(),
            ..tool()
        };
        let e = chain_from_urdf_str(text, "loop.urdf", &sel).unwrap_err();
        assert!(
            e.to_string().contains("form a loop") || e.to_string().contains("no root"),
            "{base:?}: {e}"
        );
    }
    // The fuzzer's own find, kept as a regression input: refused, in bounded time.
    let found = std::fs::read_to_string(bad("fuzz_loop.urdf")).unwrap();
    assert!(chain_from_urdf_str(&found, "fuzz_loop.urdf", &tool()).is_err());
}
