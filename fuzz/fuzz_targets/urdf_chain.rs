//! Fuzz target: any text given to the URDF reader either is refused with an error or yields a
//! chain whose kinematics and dynamics evaluate without a panic.
//!
//! Inputs starting with `<` or whitespace are URDF text as they are (the seeds and what the
//! fuzzer mutates from them). Any other input drives a structured generator instead: a URDF
//! of up to 4,000 links with every joint type, extreme numbers (1e308, NaN, ∞, 1e-300, the
//! caps' edges), parents that make trees, loops or dangling names, duplicate names, comments
//! and attributes holding `<` and `>`, and runs of nesting up to 20,000 levels deep, where
//! mutating bytes of text would take far too long to get. For those it also checks that
//! nesting beyond `MAX_URDF_DEPTH` is refused as such, and that an accepted chain has finite
//! kinematics within its limits.

#![no_main]

use impmap::robot::{chain_from_urdf_str, AnyChain, ChainSelection, GRAVITY, MAX_URDF_DEPTH};
use impmap::{with_chain, Vector};
use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use std::fmt::Write;

/// Numbers a URDF attribute may carry, ordinary and hostile.
const NUMBERS: &[&str] = &[
    "0", "1", "-1", "0.1", "-0.35", "0.5", "1.5707963", "3.14159", "2", "1e-300", "1e-12", "1e6",
    "-1e6", "1000001", "1e308", "-1e308", "1.7976931348623157e308", "NaN", "inf", "-inf", "1e", "",
];
const TYPES: &[&str] = &["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical", "bogus"];

fn number(u: &mut Unstructured) -> Result<&'static str> {
    u.choose(NUMBERS).copied()
}

fn triple(u: &mut Unstructured) -> Result<String> {
    // Mostly ordinary values, sometimes anything.
    if u.ratio(3u8, 4u8)? {
        let v: [i8; 3] = [u.int_in_range(-3..=3)?, u.int_in_range(-3..=3)?, u.int_in_range(-3..=3)?];
        Ok(format!("{} {} {}", f64::from(v[0]) * 0.1, f64::from(v[1]) * 0.1, f64::from(v[2]) * 0.1))
    } else {
        Ok(format!("{} {} {}", number(u)?, number(u)?, number(u)?))
    }
}

/// A URDF from the generator's choices, and the tip link to ask for.
fn generate(u: &mut Unstructured) -> Result<(String, String, usize)> {
    let links = if u.ratio(1u8, 8u8)? {
        u.int_in_range(100..=4000)?
    } else {
        u.int_in_range(1..=12)?
    };
    let (depth, at_link) = if u.ratio(1u8, 4u8)? {
        (u.int_in_range(1..=20_000)?, u.int_in_range(0..=links)?)
    } else {
        (0, 0)
    };
    let mut s = String::with_capacity(links * 220 + depth * 8 + 200);
    if u.arbitrary()? {
        s.push_str("<?xml version=\"1.0\"?>\n<!-- <robot><link> -->\n");
    }
    s.push_str("<robot name=\"gen\">\n");
    let nest = |s: &mut String| {
        for _ in 0..depth {
            s.push_str("<x>");
        }
        for _ in 0..depth {
            s.push_str("</x>");
        }
    };
    for i in 0..links {
        if depth > 0 && at_link == i {
            nest(&mut s);
        }
        let name = if u.ratio(1u8, 50u8)? && i > 0 { format!("l{}", i - 1) } else { format!("l{i}") };
        if u.ratio(1u8, 6u8)? {
            let _ = write!(
                s,
                "<link name=\"{name}\"><inertial><origin xyz=\"{}\"/><mass value=\"{}\"/><inertia ixx=\"{}\" iyy=\"1\" izz=\"1\" ixy=\"{}\" ixz=\"0\" iyz=\"0\"/></inertial><visual note=\"a > b\"><geometry><box size=\"1 1 1\"/></geometry></visual></link>\n",
                triple(u)?,
                number(u)?,
                number(u)?,
                number(u)?
            );
        } else {
            let _ = writeln!(s, "<link name=\"{name}\"/>");
        }
        if i == 0 {
            continue;
        }
        // Parent: usually the previous link (a long chain), sometimes any link (branches,
        // loops), sometimes one that does not exist.
        let parent = match u.int_in_range(0..=9u8)? {
            0..=6 => i - 1,
            7 | 8 => u.int_in_range(0..=links - 1)?,
            _ => links + 1,
        };
        let ty = if u.ratio(3u8, 4u8)? {
            *u.choose(&TYPES[..4])?
        } else {
            *u.choose(TYPES)?
        };
        let jname = if u.ratio(1u8, 50u8)? { format!("j{}", i - 1) } else { format!("j{i}") };
        let axis = if u.ratio(3u8, 4u8)? {
            (*u.choose(&["0 0 1", "1 0 0", "0 1 0", "0 0 -1"])?).to_owned()
        } else {
            triple(u)?
        };
        let _ = write!(
            s,
            "<joint name=\"{jname}\" type=\"{ty}\"><parent link=\"l{parent}\"/><child link=\"l{i}\"/><origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{axis}\"/>",
            triple(u)?,
            triple(u)?,
        );
        if u.arbitrary()? {
            let _ = write!(
                s,
                "<limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>",
                number(u)?,
                number(u)?,
                number(u)?,
                number(u)?
            );
        }
        if u.ratio(1u8, 30u8)? {
            let _ = write!(s, "<mimic joint=\"j{}\"/>", u.int_in_range(0..=links)?);
        }
        s.push_str("</joint>\n");
    }
    if depth > 0 && at_link == links {
        nest(&mut s);
    }
    s.push_str("</robot>\n");
    // The deepest level: `<robot>` is 1 and the run of nesting sits between its children;
    // without one, a link's `inertial/inertia` or `visual/geometry/box` is at level 4 or 5.
    let deepest = if depth > 0 { depth + 1 } else { 5 };
    let tip = format!("l{}", u.int_in_range(0..=links)?);
    Ok((s, tip, deepest))
}

fn exercise(text: &str, tips: &[&str], deepest: Option<usize>) {
    for tip in tips {
        let sel = ChainSelection::to_tip(tip);
        let result = chain_from_urdf_str(text, "fuzz.urdf", &sel);
        if let Some(d) = deepest {
            if d > MAX_URDF_DEPTH {
                let e = result.as_ref().expect_err("nesting beyond the cap is refused");
                assert!(e.reason.contains("nested more than"), "{e}");
                continue;
            }
        }
        let Ok(spec) = result else {
            continue;
        };
        let Ok(chain) = AnyChain::new(&spec) else {
            continue;
        };
        with_chain!(&chain, c, N => {
            // 0.3 rad or m on every joint, clamped to its limits.
            let q = Vector::<N>::from_fn(|i, _| {
                let l = c.joint_limits()[i];
                0.3f64.clamp(l.lower, l.upper)
            });
            let w = Vector::<6>::from_element(1.0);
            let mut kin = impmap::robot::KinematicState::<N, 6, impmap::robot::Pose>::default();
            c.kinematics_into(&q, &q, &w, &mut kin);
            if deepest.is_some() {
                // Lengths are capped at 1e6 m and there are at most 7 joints: all finite.
                assert!(
                    kin.x.position.iter().chain(kin.j.iter()).all(|v| v.is_finite()),
                    "non-finite kinematics at {q:?}: p = {:?}",
                    kin.x.position
                );
            }
            let _ = c.mass_matrix(&q);
            let _ = c.inverse_dynamics(&q, &q, &q, &GRAVITY);
            let _ = impmap::robot::SerialChain::<N, 6>::singularity_measure(c, &kin.j);
        });
    }
}

fuzz_target!(|data: &[u8]| {
    match data.first() {
        Some(b'<' | b' ' | b'\n' | b'\t' | b'\r') | None => {
            let Ok(text) = std::str::from_utf8(data) else {
                return;
            };
            exercise(text, &["tool", "tip", "tool0", "b", "link2", "panda_hand_tcp"], None);
        }
        Some(_) => {
            let mut u = Unstructured::new(&data[1..]);
            let Ok((text, tip, deepest)) = generate(&mut u) else {
                return;
            };
            exercise(&text, &[&tip, "l1", "l6"], Some(deepest));
        }
    }
});
