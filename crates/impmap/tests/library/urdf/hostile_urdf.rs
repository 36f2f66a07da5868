//! URDF files written to break the reader: deep nesting, huge numbers, overflowing axes,
//! duplicate names, impossible locks, an empty file, and files of many thousand links. Each is
//! refused with the file, the line and the element named, or (for the large files) read in
//! work linear in their size.

use impmap::robot::{chain_from_urdf_file, chain_from_urdf_str, ChainSelection, UrdfError, MAX_URDF_DEPTH};
use std::time::Instant;

/// A two-joint chain `base → j1 → arm → j2 → tip`, its joints' origins, axes and limits as given.
fn chain(j1: &str, j2: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="base"/>
  <link name="arm"/>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>{j1}</joint>
  <joint name="j2" type="revolute"><parent link="arm"/><child link="tip"/>{j2}</joint>
</robot>
"#
    )
}

const PLAIN: &str =
    r#"<origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>"#;

fn tip() -> ChainSelection {
    ChainSelection::to_tip("tip")
}

fn refuse(text: &str, sel: &ChainSelection) -> UrdfError {
    match chain_from_urdf_str(text, "hostile.urdf", sel) {
        Err(e) => e,
        Ok(spec) => panic!("accepted: {} joints", spec.dof()),
    }
}

#[track_caller]
fn expect(e: &UrdfError, line: Option<usize>, element: Option<&str>, words: &[&str]) {
    let msg = e.to_string();
    assert_eq!(e.file, "hostile.urdf", "{msg}");
    assert_eq!(e.line, line, "{msg}");
    assert_eq!(e.element.as_deref(), element, "{msg}");
    for w in words {
        assert!(msg.contains(w), "`{w}` missing from: {msg}");
    }
}

/// The valid chain with `depth` nested `<extra>` elements after it, inside `<robot>`.
fn nested(depth: usize) -> String {
    let text = chain(PLAIN, PLAIN);
    let end = text.rfind("</robot>").unwrap();
    format!(
        "{}{}{}{}",
        &text[..end],
        "<extra>".repeat(depth),
        "</extra>".repeat(depth),
        &text[end..]
    )
}

#[test]
fn deep_nesting_is_refused_before_parsing_at_the_line_it_passes_the_cap() {
    // 15,000 levels overflowed the XML reader's stack (the process aborted).
    let e = refuse(&nested(15_000), &tip());
    // `<robot>` is level 1, so the first `<extra>` too deep is on the last chain line (line 7).
    expect(
        &e,
        Some(7),
        None,
        &["nested more than", &MAX_URDF_DEPTH.to_string(), "levels deep"],
    );
    // One level within the cap passes the check (the reader ignores unknown elements).
    let ok = nested(MAX_URDF_DEPTH - 1);
    assert_eq!(chain_from_urdf_str(&ok, "ok.urdf", &tip()).unwrap().dof(), 2);
    let e = refuse(&nested(MAX_URDF_DEPTH), &tip());
    assert!(e.to_string().contains("nested more than"), "{e}");
}

#[test]
fn the_nesting_check_skips_comments_declarations_and_self_closing_elements() {
    // `<` and `>` inside comments, CDATA, attribute values and declarations open no element.
    let head = format!(
        "<?xml version=\"1.0\"?>\n{}\n<robot name=\"r\"><extra note=\"a > b\" other='c>'/><extra><![CDATA[<a><b>]]></extra>",
        "<!-- <a><b> -->".repeat(2 * MAX_URDF_DEPTH)
    );
    let deep = chain(PLAIN, PLAIN).replacen("<robot name=\"r\">", &head, 1);
    assert_eq!(chain_from_urdf_str(&deep, "ok.urdf", &tip()).unwrap().dof(), 2);
}

#[test]
fn deep_nesting_is_refused_from_a_file_with_the_file_named() {
    let dir = std::env::temp_dir().join(format!("impmap-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("deep.urdf");
    std::fs::write(&path, nested(15_000)).unwrap();
    let e = chain_from_urdf_file(&path, &tip()).unwrap_err();
    assert_eq!(e.file, path.display().to_string());
    assert_eq!(e.line, Some(7));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn lengths_beyond_the_cap_are_refused_at_their_joint_or_link() {
    let huge = r#"<origin xyz="1e308 0 0"/><axis xyz="0 0 1"/>"#;
    let e = refuse(&chain(PLAIN, huge), &tip());
    expect(&e, Some(6), Some("joint `j2`"), &["origin", "1e6 m"]);
    // Just within the cap is a valid (if odd) chain.
    let big = r#"<origin xyz="1e6 0 0"/><axis xyz="0 0 1"/>"#;
    assert!(chain_from_urdf_str(&chain(PLAIN, big), "ok.urdf", &tip()).is_ok());
    // An inertial's origin too.
    let text = chain(PLAIN, PLAIN).replace(
        "<link name=\"arm\"/>",
        r#"<link name="arm"><inertial><origin xyz="0 -2e6 0"/><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#,
    );
    let e = refuse(&text, &tip());
    expect(&e, Some(3), Some("link `arm`"), &["origin", "1e6 m"]);
}

#[test]
fn an_axis_too_large_to_normalise_is_refused_at_its_joint() {
    // |(1e308, 1e308, 0)| overflows: the reader used to pass a zero axis on, unlocated.
    let e = refuse(&chain(PLAIN, r#"<axis xyz="1e308 1e308 0"/>"#), &tip());
    expect(
        &e,
        Some(6),
        Some("joint `j2`"),
        &["axis [1e308, 1e308, 0.0]", "at most 1e6"],
    );
    // A large but representable one is a direction like any other.
    let spec = chain_from_urdf_str(&chain(PLAIN, r#"<axis xyz="1e5 1e5 0"/>"#), "ok.urdf", &tip()).unwrap();
    let a = spec.joints[1].axis;
    assert!(
        (a[0] - 0.5f64.sqrt()).abs() < 1e-15 && (a[1] - 0.5f64.sqrt()).abs() < 1e-15,
        "{a:?}"
    );
}

#[test]
fn duplicate_link_and_joint_names_are_refused_at_the_second() {
    let text = chain(PLAIN, PLAIN).replace(
        "<link name=\"tip\"/>",
        "<link name=\"arm\"/>\n  <link name=\"tip\"/>",
    );
    let e = refuse(&text, &tip());
    expect(&e, Some(4), Some("link `arm`"), &["defined twice", "line 3"]);
    let text = chain(PLAIN, PLAIN).replace(
        "<joint name=\"j2\"",
        "<joint name=\"j1\" type=\"fixed\"><parent link=\"tip\"/><child link=\"more\"/></joint>\n  <joint name=\"j2\"",
    );
    let text = text.replace(
        "<link name=\"tip\"/>",
        "<link name=\"tip\"/><link name=\"more\"/>",
    );
    let e = refuse(&text, &tip());
    expect(&e, Some(6), Some("joint `j1`"), &["defined twice", "line 5"]);
}

#[test]
fn locks_of_fixed_joints_and_locks_beyond_the_limits_are_refused() {
    let text = chain(PLAIN, PLAIN).replace(
        "</robot>",
        "  <link name=\"cam\"/>\n  <joint name=\"jc\" type=\"fixed\"><parent link=\"tip\"/><child link=\"cam\"/></joint>\n</robot>",
    );
    let sel = |joint: &str, v: f64| ChainSelection {
        lock: vec![(joint.to_owned(), v)],
        ..tip()
    };
    let e = refuse(&text, &sel("jc", 0.0));
    expect(
        &e,
        Some(8),
        Some("joint `jc`"),
        &["fixed joint", "cannot be locked"],
    );
    let e = refuse(&text, &sel("j2", 1.5));
    expect(&e, Some(6), Some("joint `j2`"), &["lock value 1.5", "[-1, 1]"]);
    // At the limit is fine; the chain is then one joint.
    assert_eq!(
        chain_from_urdf_str(&text, "ok.urdf", &sel("j2", 1.0))
            .unwrap()
            .dof(),
        1
    );
}

#[test]
fn an_empty_file_and_a_file_without_links_say_so() {
    for text in ["", "   \n", "<robot name=\"r\"/>", "<robot name=\"r\"></robot>"] {
        let e = refuse(text, &tip());
        let msg = e.to_string();
        assert!(
            e.file == "hostile.urdf" && !msg.contains("no root link"),
            "{text:?}: {msg}"
        );
        assert!(
            msg.contains("the file is empty") || msg.contains("defines no link"),
            "{text:?}: {msg}"
        );
    }
}

/// A chain of one revolute joint, then `n` fixed joints in a row to the tip, with a side
/// branch of one link and fixed joint at each: about 330 bytes per link.
fn long_chain(n: usize) -> String {
    let mut s = String::with_capacity(n * 340 + 400);
    s.push_str("<robot name=\"long\">\n  <link name=\"base\"/>\n  <link name=\"l0\"/>\n");
    s.push_str("  <joint name=\"j0\" type=\"revolute\"><parent link=\"base\"/><child link=\"l0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n");
    for i in 1..=n {
        s.push_str(&format!(
            "  <link name=\"l{i}\"><inertial><mass value=\"0.001\"/><inertia ixx=\"1e-6\" iyy=\"1e-6\" izz=\"1e-6\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n  <joint name=\"f{i}\" type=\"fixed\"><parent link=\"l{p}\"/><child link=\"l{i}\"/><origin xyz=\"0.0001 0 0\"/></joint>\n  <link name=\"s{i}\"/>\n  <joint name=\"g{i}\" type=\"fixed\"><parent link=\"l{i}\"/><child link=\"s{i}\"/></joint>\n",
            p = i - 1
        ));
    }
    s.push_str("</robot>\n");
    s
}

/// The fastest of three reads of `text` [s].
fn read_time(text: &str, tip: &str) -> f64 {
    (0..3)
        .map(|_| {
            let t = Instant::now();
            let spec = chain_from_urdf_str(text, "long.urdf", &ChainSelection::to_tip(tip)).unwrap();
            assert_eq!(spec.dof(), 1);
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_file_of_many_links_is_read_in_linear_work() {
    // 6,000 and 12,000 links (2 and 4 MB): the reader walked to the root from every link and
    // located every joint by scanning from the start of the text, so doubling the file took
    // four times as long. Linear work takes twice as long; 3x leaves room for a busy machine.
    let (n, m) = (6_000, 12_000);
    let (small, large) = (long_chain(n), long_chain(m));
    assert!(large.len() > 4_000_000, "{}", large.len());
    let (ts, tl) = (
        read_time(&small, &format!("l{n}")),
        read_time(&large, &format!("l{m}")),
    );
    let spec = chain_from_urdf_str(&large, "long.urdf", &ChainSelection::to_tip(&format!("l{m}"))).unwrap();
    // Every link of the row rides on the one moving body: n_links × 1 g.
    assert!(
        (spec.bodies[0].mass - m as f64 * 0.001).abs() < 1e-9,
        "{}",
        spec.bodies[0].mass
    );
    assert!((spec.tip_placement.position[0] - m as f64 * 1e-4).abs() < 1e-9);
    assert!(
        tl / ts < 3.0,
        "{n} links: {ts:.3} s, {m} links: {tl:.3} s (ratio {:.2})",
        tl / ts
    );
}
