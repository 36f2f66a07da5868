//! Reading a serial chain out of a URDF description (parsed by `urdf-rs`).
//!
//! The chain runs from a base link (default: the root link) to a tip link, which may be any
//! link downstream of it, including one attached by fixed joints. Revolute, continuous and
//! prismatic joints move; fixed joints and locked joints fold into the next placement.
//! `origin` is `(xyz, rpy)` with `R = Rz(y) Ry(p) Rx(r)`; `axis` defaults to `(1, 0, 0)` and
//! is normalised. Numbers are used exactly as written (the UR5's `1.57079632679` is not
//! rounded to π/2).
//!
//! Limits: `lower`/`upper` of revolute and prismatic joints are kept, continuous joints have
//! none; a `velocity` or `effort` of 0 (what URDF 1.0 leaves when the attribute is missing)
//! means "not given" and is kept as `+∞`. A joint with no `<limit>` element at all has no
//! limits.
//!
//! Caps: elements nest at most [`MAX_URDF_DEPTH`] levels deep, and every origin coordinate
//! (joints' and inertials') and axis component is at most [`MAX_URDF_LENGTH`] in magnitude;
//! names of links and of joints are unique. Each refusal names the file, the line and the
//! element.

use super::chain::{joint_motion, ChainSpec, JointKind, JointLimits, JointSpec, MAX_JOINTS};
use super::inertia::BodyInertia;
use super::pose::Pose;
use super::so3;
use crate::{Matrix, Vector};
use std::collections::{HashMap, HashSet};
use std::fmt;
use std::path::Path;

/// The deepest element nesting a URDF may have, `<robot>` being level 1. A URDF needs about
/// six levels (`robot/link/visual/geometry/mesh`); the XML reader recurses once per level, so
/// deeper files are refused by a linear scan before they are parsed (15,000 levels overflowed
/// its stack).
pub const MAX_URDF_DEPTH: usize = 100;

/// The largest length a URDF may give \[m\]: every coordinate of a joint's or an inertial's
/// origin. Larger values (a robot is not a kilometre long) only serve to overflow the
/// kinematics to `inf` and `NaN`.
pub const MAX_URDF_LENGTH: f64 = 1e6;

/// What a URDF reader refuses, with where: the file, the line (when it can be located) and
/// the joint or link concerned.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfError {
    /// The file (or the name given for a string source).
    pub file: String,
    /// 1-based line of the offending element, when known.
    pub line: Option<usize>,
    /// `joint `name`` or `link `name``, when one element is at fault.
    pub element: Option<String>,
    /// What is wrong, and what would be valid.
    pub reason: String,
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": ")?;
        if let Some(e) = &self.element {
            write!(f, "{e}: ")?;
        }
        f.write_str(&self.reason)
    }
}

impl std::error::Error for UrdfError {}

/// Which chain to take out of a URDF, and which joints to hold.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChainSelection {
    /// Base link; `None` for the root link.
    pub base: Option<String>,
    /// Tip link.
    pub tip: String,
    /// Joints held at a value (\[rad\] or \[m\]): folded into the placements. Joints off the
    /// base–tip path may be named too (they do not change the kinematics).
    pub lock: Vec<(String, f64)>,
}

impl ChainSelection {
    /// The chain from the root link to `tip`, nothing locked.
    #[must_use]
    pub fn to_tip(tip: &str) -> Self {
        Self {
            base: None,
            tip: tip.to_owned(),
            lock: Vec::new(),
        }
    }
}

/// Reads the chain `sel` out of the URDF file at `path`.
///
/// # Errors
/// [`UrdfError`] when the file cannot be read or parsed, or the chain is refused (see
/// [`chain_from_urdf_str`]).
pub fn chain_from_urdf_file(path: &Path, sel: &ChainSelection) -> Result<ChainSpec, UrdfError> {
    use std::io::Read;
    let file = path.display().to_string();
    let refuse = |reason: String| UrdfError {
        file: file.clone(),
        line: None,
        element: None,
        reason,
    };
    // Inspected before it is opened or read: a device or a pipe would be read without end.
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => {
            return Err(refuse(
                "not a regular file (a device, a pipe or a folder); give a URDF file".to_owned(),
            ))
        }
        Ok(m) if m.len() > MAX_URDF_BYTES => return Err(refuse(too_big(m.len()))),
        _ => {}
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_URDF_BYTES + 1).read_to_string(&mut text))
        .map_err(|e| refuse(format!("cannot read the URDF file: {e}")))?;
    if text.len() as u64 > MAX_URDF_BYTES {
        return Err(refuse(too_big(text.len() as u64)));
    }
    chain_from_urdf_str(&text, &file, sel)
}

/// Most bytes of a URDF file [`chain_from_urdf_file`] reads: 256 MiB (the shipped arms' are
/// tens of kB).
pub const MAX_URDF_BYTES: u64 = 256 << 20;

/// The refusal of a URDF file of `bytes` bytes, beyond [`MAX_URDF_BYTES`].
fn too_big(bytes: u64) -> String {
    format!(
        "{bytes} bytes; a URDF file may have at most {MAX_URDF_BYTES} bytes ({} MiB)",
        MAX_URDF_BYTES >> 20
    )
}

/// Reads the chain `sel` out of the URDF text `text`; `file` names it in errors.
///
/// Linear in the size of the text: each link is walked through once, and lines are located
/// only for an error.
///
/// # Errors
/// [`UrdfError`] for an empty file; elements nested deeper than [`MAX_URDF_DEPTH`] (refused
/// before parsing); malformed XML; a file without links; two links or two joints of one name;
/// a missing base, tip or parent link; a tip not downstream of the base; a floating, planar or
/// spherical joint on the chain; a zero or non-finite axis, or one with a component beyond
/// [`MAX_URDF_LENGTH`]; a non-finite origin or one beyond [`MAX_URDF_LENGTH`] (any joint's, or
/// an inertial's); a `<mimic>` joint on the chain that is not locked; a locked joint that does
/// not exist, is not revolute, continuous or prismatic, or whose lock value is not finite or
/// lies outside its limits; more than [`MAX_JOINTS`] moving joints.
pub fn chain_from_urdf_str(text: &str, file: &str, sel: &ChainSelection) -> Result<ChainSpec, UrdfError> {
    let err = |line: Option<usize>, element: Option<String>, reason: String| UrdfError {
        file: file.to_owned(),
        line,
        element,
        reason,
    };
    if text.trim().is_empty() {
        return Err(err(
            None,
            None,
            "the file is empty; a URDF is a <robot> element holding links and joints".into(),
        ));
    }
    if let Some(at) = too_deep_at(text) {
        return Err(err(
            Some(line_at(text, at)),
            None,
            format!(
                "its elements are nested more than {MAX_URDF_DEPTH} levels deep (a URDF needs about six); refused before parsing"
            ),
        ));
    }
    let robot = urdf_rs::read_from_string(text).map_err(|e| {
        let msg = e.to_string();
        err(
            line_from_message(text, &msg),
            None,
            format!("not a valid URDF: {msg}"),
        )
    })?;
    if robot.links.is_empty() {
        return Err(err(
            None,
            None,
            "the file defines no link; a chain needs its links and the joints between them".into(),
        ));
    }
    let joint_line = |name: &str| line_of(text, "joint", name);
    let link_line = |name: &str| line_of(text, "link", name);

    // Names are keys: a second link or joint of the same name is refused where it stands.
    let mut link_index: HashMap<&str, usize> = HashMap::with_capacity(robot.links.len());
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(twice(text, file, "link", &l.name));
        }
    }
    let mut joint_index: HashMap<&str, usize> = HashMap::with_capacity(robot.joints.len());
    for (i, j) in robot.joints.iter().enumerate() {
        if joint_index.insert(j.name.as_str(), i).is_some() {
            return Err(twice(text, file, "joint", &j.name));
        }
    }
    let mut parent_joint: HashMap<&str, usize> = HashMap::with_capacity(robot.joints.len());
    for (i, j) in robot.joints.iter().enumerate() {
        for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !link_index.contains_key(l.as_str()) {
                return Err(err(
                    joint_line(&j.name),
                    Some(format!("joint `{}`", j.name)),
                    format!("its {role} link `{l}` is not defined in the file"),
                ));
            }
        }
        if parent_joint.insert(j.child.link.as_str(), i).is_some() {
            return Err(err(
                joint_line(&j.name),
                Some(format!("link `{}`", j.child.link)),
                "has more than one parent joint; a URDF must be a tree".into(),
            ));
        }
        let (xyz, rpy) = (j.origin.xyz.0, j.origin.rpy.0);
        if let Some(reason) = origin_fault(&xyz, &rpy) {
            return Err(err(
                joint_line(&j.name),
                Some(format!("joint `{}`", j.name)),
                reason,
            ));
        }
    }
    let link_list = || {
        let mut v: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        v.sort_unstable();
        v.join(", ")
    };
    // A URDF is a tree: walking up from any link must reach a root (a joint whose child is
    // its own ancestor would loop forever). Each link is walked through once: a walk stops at
    // a link already known to reach a root, so the check is linear in the number of links.
    const NEW: u8 = 0;
    const ON_WALK: u8 = 1;
    const ROOTED: u8 = 2;
    let mut state = vec![NEW; robot.links.len()];
    let mut walk = Vec::new();
    for start in 0..robot.links.len() {
        let mut cur = start;
        walk.clear();
        while state[cur] == NEW {
            state[cur] = ON_WALK;
            walk.push(cur);
            match parent_joint.get(robot.links[cur].name.as_str()) {
                Some(&i) => cur = link_index[robot.joints[i].parent.link.as_str()],
                None => break,
            }
        }
        if state[cur] == ON_WALK && parent_joint.contains_key(robot.links[cur].name.as_str()) {
            let name = robot.links[cur].name.as_str();
            let i = parent_joint[name];
            return Err(err(
                joint_line(&robot.joints[i].name),
                Some(format!("joint `{}`", robot.joints[i].name)),
                format!("the joints form a loop through link `{name}`; a URDF must be a tree"),
            ));
        }
        for &w in &walk {
            state[w] = ROOTED;
        }
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !parent_joint.contains_key(l))
        .collect();
    let base = match &sel.base {
        Some(b) => b.clone(),
        None => match roots.as_slice() {
            [r] => (*r).to_owned(),
            [] => {
                return Err(err(
                    None,
                    None,
                    "the file has no root link (every link has a parent)".into(),
                ))
            }
            many => {
                return Err(err(
                    None,
                    None,
                    format!(
                        "the file has several root links ({}); name the base link",
                        many.join(", ")
                    ),
                ))
            }
        },
    };
    for (what, l) in [("base", &base), ("tip", &sel.tip)] {
        if !link_index.contains_key(l.as_str()) {
            return Err(err(
                None,
                Some(format!("link `{l}`")),
                format!(
                    "the {what} link is not defined in the file (its links: {})",
                    link_list()
                ),
            ));
        }
    }
    // Locks: every named joint must exist and move, with a finite value within its limits.
    let mut locks: HashMap<&str, f64> = HashMap::new();
    for (name, v) in &sel.lock {
        let Some(&ji) = joint_index.get(name.as_str()) else {
            let mut names: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
            names.sort_unstable();
            return Err(err(
                None,
                Some(format!("joint `{name}`")),
                format!(
                    "cannot lock it: no such joint in the file (its joints: {})",
                    names.join(", ")
                ),
            ));
        };
        let j = &robot.joints[ji];
        let lock_err = |reason: String| err(joint_line(name), Some(format!("joint `{name}`")), reason);
        if !v.is_finite() {
            return Err(lock_err(format!("lock value {v} is not finite")));
        }
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(lock_err(format!(
                    "it is a {} joint and cannot be locked (only revolute, continuous and prismatic joints hold a value)",
                    format!("{other:?}").to_lowercase()
                )))
            }
        };
        let l = limits_of(j);
        if !(l.lower <= *v && *v <= l.upper) {
            let unit = if kind == JointKind::Revolute { "rad" } else { "m" };
            return Err(lock_err(format!(
                "lock value {v} lies outside its limits [{}, {}] [{unit}]",
                l.lower, l.upper
            )));
        }
        locks.insert(name.as_str(), *v);
    }
    // The path, walked from the tip up to the base.
    let mut path = Vec::new();
    let mut link = sel.tip.as_str();
    while link != base {
        match parent_joint.get(link) {
            Some(&i) => {
                path.push(i);
                link = robot.joints[i].parent.link.as_str();
            }
            None => {
                return Err(err(
                    link_line(&sel.tip),
                    Some(format!("link `{}`", sel.tip)),
                    format!("the tip is not downstream of the base link `{base}`"),
                ))
            }
        }
    }
    path.reverse();

    let mut joints = Vec::new();
    let mut acc = Pose::identity();
    // Which moving body each link on the path belongs to (None: the base side) and its
    // placement in that body's frame.
    let mut owner: HashMap<&str, (Option<usize>, Pose)> = HashMap::new();
    owner.insert(base.as_str(), (None, Pose::identity()));
    for &i in &path {
        let j = &robot.joints[i];
        let at = |reason: String| err(joint_line(&j.name), Some(format!("joint `{}`", j.name)), reason);
        let (xyz, rpy) = (j.origin.xyz.0, j.origin.rpy.0);
        let origin = Pose::new(Vector::<3>::from(xyz), so3::from_rpy(rpy[0], rpy[1], rpy[2]));
        let placement = acc.compose(&origin);
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                acc = placement;
                owner.insert(j.child.link.as_str(), (joints.len().checked_sub(1), acc));
                continue;
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(at(format!(
                    "a {} joint cannot be part of a serial chain (only revolute, continuous, prismatic and fixed)",
                    format!("{other:?}").to_lowercase()
                )))
            }
        };
        let axis = unit_axis(&j.axis.xyz.0).map_err(&at)?;
        if let Some(&v) = locks.get(j.name.as_str()) {
            acc = placement.compose(&joint_motion(kind, &axis, v));
            owner.insert(j.child.link.as_str(), (joints.len().checked_sub(1), acc));
            continue;
        }
        if let Some(m) = &j.mimic {
            return Err(at(format!(
                "it mimics joint `{}`; a mimic joint on the chain must be locked explicitly (e.g. --lock {}=0)",
                m.joint, j.name
            )));
        }
        let limits = limits_of(j);
        if limits.lower.is_nan() || limits.upper.is_nan() || limits.lower > limits.upper {
            return Err(at(format!(
                "its limits lower={} upper={} are not ordered",
                j.limit.lower, j.limit.upper
            )));
        }
        joints.push(JointSpec {
            name: j.name.clone(),
            kind,
            placement,
            axis,
            limits,
        });
        acc = Pose::identity();
        owner.insert(j.child.link.as_str(), (Some(joints.len() - 1), acc));
    }
    if joints.is_empty() {
        return Err(err(
            None,
            None,
            format!("the chain from `{base}` to `{}` has no moving joint", sel.tip),
        ));
    }
    if joints.len() > MAX_JOINTS {
        return Err(err(
            None,
            None,
            format!(
                "the chain from `{base}` to `{}` has {} moving joints; at most {MAX_JOINTS} are supported (lock the others)",
                sel.tip,
                joints.len()
            ),
        ));
    }
    let (bodies, unmodelled) = bodies_of(&robot, text, file, &owner, &parent_joint, &locks, joints.len())?;
    let mut locked: Vec<(String, f64)> = sel.lock.clone();
    locked.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(ChainSpec {
        base,
        tip: sel.tip.clone(),
        joints,
        tip_placement: acc,
        locked,
        bodies,
        unmodelled,
    })
}

/// Every link's inertial, attached to the moving body it rides on rigidly (through fixed and
/// locked joints, on the chain or off it) and combined per body in that body's frame; and the
/// off-chain moving joints that are not locked (their links are left out).
fn bodies_of<'a>(
    robot: &'a urdf_rs::Robot,
    text: &str,
    file: &str,
    owner: &HashMap<&'a str, (Option<usize>, Pose)>,
    parent_joint: &HashMap<&'a str, usize>,
    locks: &HashMap<&str, f64>,
    dof: usize,
) -> Result<(Vec<BodyInertia>, Vec<String>), UrdfError> {
    // Resolve each link: walk up to a link of the path, then compose back down.
    let mut placed: HashMap<&str, Option<(Option<usize>, Pose)>> = HashMap::new();
    let mut unmodelled = Vec::new();
    let mut seen: HashSet<&str> = HashSet::new();
    for l in &robot.links {
        let mut chain_up = Vec::new();
        let mut cur = l.name.as_str();
        let resolved = loop {
            if let Some(o) = owner.get(cur) {
                break Some(*o);
            }
            if let Some(p) = placed.get(cur) {
                break *p;
            }
            match parent_joint.get(cur) {
                Some(&ji) => {
                    chain_up.push(ji);
                    cur = robot.joints[ji].parent.link.as_str();
                }
                None => break None, // above the base, or another tree
            }
        };
        let mut state = resolved;
        for &ji in chain_up.iter().rev() {
            let j = &robot.joints[ji];
            state = match state {
                None => None,
                Some((body, t)) => {
                    let (xyz, rpy) = (j.origin.xyz.0, j.origin.rpy.0);
                    let origin = Pose::new(Vector::<3>::from(xyz), so3::from_rpy(rpy[0], rpy[1], rpy[2]));
                    // A locked joint's axis must be a direction; others are not used.
                    let unit = match (unit_axis(&j.axis.xyz.0), locks.contains_key(j.name.as_str())) {
                        (Ok(u), _) => u,
                        (Err(reason), true) => {
                            return Err(UrdfError {
                                file: file.to_owned(),
                                line: line_of(text, "joint", &j.name),
                                element: Some(format!("joint `{}`", j.name)),
                                reason,
                            })
                        }
                        (Err(_), false) => Vector::zeros(),
                    };
                    let moving = match j.joint_type {
                        urdf_rs::JointType::Fixed => Some(Pose::identity()),
                        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => locks
                            .get(j.name.as_str())
                            .map(|&v| joint_motion(JointKind::Revolute, &unit, v)),
                        urdf_rs::JointType::Prismatic => locks
                            .get(j.name.as_str())
                            .map(|&v| joint_motion(JointKind::Prismatic, &unit, v)),
                        _ => None,
                    };
                    match moving {
                        Some(m) if body.is_some() => Some((body, t.compose(&origin).compose(&m))),
                        Some(_) => None, // rides on the base: not part of the dynamics
                        None => {
                            if body.is_some() && seen.insert(j.name.as_str()) {
                                unmodelled.push(j.name.clone());
                            }
                            None
                        }
                    }
                }
            };
            placed.insert(robot.joints[ji].child.link.as_str(), state);
        }
    }
    let mut bodies = vec![BodyInertia::ZERO; dof];
    for l in &robot.links {
        let Some((Some(b), t)) = owner
            .get(l.name.as_str())
            .copied()
            .or_else(|| placed.get(l.name.as_str()).copied().flatten())
        else {
            continue;
        };
        let inertial = &l.inertial;
        let m = inertial.mass.value;
        let i = &inertial.inertia;
        let tensor = Matrix::<3, 3>::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
        let (xyz, rpy) = (inertial.origin.xyz.0, inertial.origin.rpy.0);
        let bad = |reason: String| UrdfError {
            file: file.to_owned(),
            line: line_of(text, "link", &l.name),
            element: Some(format!("link `{}`", l.name)),
            reason,
        };
        if !(m.is_finite() && m >= 0.0) {
            return Err(bad(format!("its mass {m} must be finite and >= 0 [kg]")));
        }
        if tensor
            .iter()
            .chain(xyz.iter())
            .chain(rpy.iter())
            .any(|v| !v.is_finite())
        {
            return Err(bad("its inertial has a non-finite number".into()));
        }
        if let Some(reason) = origin_fault(&xyz, &rpy) {
            return Err(bad(reason.replacen("its origin", "its inertial's origin", 1)));
        }
        if !positive_semidefinite(&tensor) {
            return Err(bad(format!(
                "its inertia tensor (ixx {} iyy {} izz {} ixy {} ixz {} iyz {}) is not positive semi-definite",
                i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz
            )));
        }
        let frame = Pose::new(Vector::<3>::from(xyz), so3::from_rpy(rpy[0], rpy[1], rpy[2]));
        let link_body = BodyInertia {
            mass: m,
            com: Vector::zeros(),
            inertia: tensor,
        };
        let at = t.compose(&frame);
        bodies[b] = bodies[b].combined(&link_body, &at.position, &at.rotation);
    }
    unmodelled.sort();
    Ok((bodies, unmodelled))
}

/// A joint's limits as [`JointLimits`]: see the module's documentation for what a missing
/// `<limit>` element, a continuous joint and a zero velocity or effort mean.
fn limits_of(j: &urdf_rs::Joint) -> JointLimits {
    let l = &j.limit;
    let given = |v: f64| if v == 0.0 { f64::INFINITY } else { v };
    let no_limit_element = l.lower == 0.0 && l.upper == 0.0 && l.velocity == 0.0 && l.effort == 0.0;
    if no_limit_element {
        JointLimits::NONE
    } else if j.joint_type == urdf_rs::JointType::Continuous {
        JointLimits {
            velocity: given(l.velocity),
            effort: given(l.effort),
            ..JointLimits::NONE
        }
    } else {
        JointLimits {
            lower: l.lower,
            upper: l.upper,
            velocity: given(l.velocity),
            effort: given(l.effort),
        }
    }
}

/// What is wrong with an origin `(xyz [m], rpy [rad])`, if anything: a non-finite number, or a
/// coordinate or angle beyond [`MAX_URDF_LENGTH`] in magnitude.
fn origin_fault(xyz: &[f64; 3], rpy: &[f64; 3]) -> Option<String> {
    if xyz.iter().chain(rpy.iter()).any(|v| !v.is_finite()) {
        return Some(format!("its origin xyz={xyz:?} rpy={rpy:?} is not finite"));
    }
    if xyz.iter().chain(rpy.iter()).any(|v| v.abs() > MAX_URDF_LENGTH) {
        return Some(format!(
            "its origin xyz={xyz:?} rpy={rpy:?} is too large: each coordinate must be at most {MAX_URDF_LENGTH:e} m (and each angle {MAX_URDF_LENGTH:e} rad) in magnitude"
        ));
    }
    None
}

/// The unit vector along a joint's `axis`, or why there is none: a non-finite component, a
/// component beyond [`MAX_URDF_LENGTH`] in magnitude (its norm could overflow), or a norm of at
/// most 1e-12.
fn unit_axis(a: &[f64; 3]) -> Result<Vector<3>, String> {
    if a.iter().any(|v| v.is_finite() && v.abs() > MAX_URDF_LENGTH) {
        return Err(format!(
            "its axis {a:?} has a component beyond {MAX_URDF_LENGTH:e} in magnitude (at most 1e6 each); give a direction such as a unit vector"
        ));
    }
    let v = Vector::<3>::from(*a);
    let norm = v.norm();
    if !(a.iter().all(|v| v.is_finite()) && norm > 1e-12) {
        return Err(format!(
            "its axis {a:?} is zero or not finite; give a non-zero direction"
        ));
    }
    Ok(v / norm)
}

/// The refusal of a second `<tag name="name">`, located at it and naming the first.
fn twice(text: &str, file: &str, tag: &str, name: &str) -> UrdfError {
    let first = line_of_nth(text, tag, name, 0);
    UrdfError {
        file: file.to_owned(),
        line: line_of_nth(text, tag, name, 1),
        element: Some(format!("{tag} `{name}`")),
        reason: match first {
            Some(l) => format!("is defined twice (first on line {l}); names must be unique"),
            None => "is defined twice; names must be unique".into(),
        },
    }
}

/// The byte offset of the first start tag nested deeper than [`MAX_URDF_DEPTH`], if any: one
/// linear pass over the text counting start and end tags, skipping comments, CDATA sections,
/// processing instructions, declarations, self-closing tags and quoted attribute values. It
/// does not check the XML (the parser does that, once the depth is known to be safe).
fn too_deep_at(text: &str) -> Option<usize> {
    let b = text.as_bytes();
    let skip_past = |from: usize, end: &str| text[from..].find(end).map_or(b.len(), |e| from + e + end.len());
    let mut depth = 0usize;
    let mut i = 0;
    while let Some(off) = text[i..].find('<') {
        let at = i + off;
        let rest = &text[at..];
        if rest.starts_with("<!--") {
            i = skip_past(at + 4, "-->");
        } else if rest.starts_with("<![CDATA[") {
            i = skip_past(at + 9, "]]>");
        } else if rest.starts_with("<?") {
            i = skip_past(at + 2, "?>");
        } else if rest.starts_with("<!") {
            // A declaration such as <!DOCTYPE …>, whose internal subset `[…]` may hold tags.
            let mut brackets = 0usize;
            let mut j = at + 2;
            while j < b.len() && !(b[j] == b'>' && brackets == 0) {
                match b[j] {
                    b'[' => brackets += 1,
                    b']' => brackets = brackets.saturating_sub(1),
                    _ => {}
                }
                j += 1;
            }
            i = (j + 1).min(b.len());
        } else if rest.starts_with("</") {
            depth = depth.saturating_sub(1);
            i = skip_past(at + 2, ">");
        } else {
            let mut j = at + 1;
            let mut quote = None;
            while j < b.len() {
                match (quote, b[j]) {
                    (Some(q), c) if c == q => quote = None,
                    (None, c @ (b'"' | b'\'')) => quote = Some(c),
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            if !(j < b.len() && b[j - 1] == b'/') {
                depth += 1;
                if depth > MAX_URDF_DEPTH {
                    return Some(at);
                }
            }
            i = (j + 1).min(b.len());
        }
        if i >= b.len() {
            break;
        }
    }
    None
}

/// The 1-based line of byte offset `at` of `text`.
fn line_at(text: &str, at: usize) -> usize {
    text.as_bytes()[..at.min(text.len())]
        .iter()
        .filter(|&&c| c == b'\n')
        .count()
        + 1
}

/// All principal minors of the symmetric 3×3 `a` are ≥ 0 (to round-off).
fn positive_semidefinite(a: &crate::Matrix<3, 3>) -> bool {
    let tol = 1e-12 * a.amax().max(f64::MIN_POSITIVE);
    let m2 = |i: usize, j: usize| a[(i, i)] * a[(j, j)] - a[(i, j)] * a[(j, i)];
    (0..3).all(|k| a[(k, k)] >= -tol)
        && m2(0, 1) >= -tol * a.amax()
        && m2(0, 2) >= -tol * a.amax()
        && m2(1, 2) >= -tol * a.amax()
        && a.determinant() >= -tol * a.amax() * a.amax()
}

/// 1-based line of the first `<tag … name="name"` element in `text`, if it can be found.
/// Linear in the text; called only to locate an error.
fn line_of(text: &str, tag: &str, name: &str) -> Option<usize> {
    line_of_nth(text, tag, name, 0)
}

/// 1-based line of the `k`-th (from 0) `<tag … name="name"` element in `text`, if there is one.
fn line_of_nth(text: &str, tag: &str, name: &str, k: usize) -> Option<usize> {
    let mut found = Vec::new();
    for quote in ['"', '\''] {
        let needle = format!("name={quote}{name}{quote}");
        let mut from = 0;
        while let Some(off) = text[from..].find(&needle) {
            let at = from + off;
            if let Some(lt) = text[..at].rfind('<') {
                let head = &text[lt + 1..at];
                if head.starts_with(tag)
                    && head[tag.len()..].starts_with(char::is_whitespace)
                    && !head.contains('>')
                {
                    found.push(lt);
                }
            }
            from = at + needle.len();
        }
    }
    found.sort_unstable();
    found.get(k).map(|&lt| line_at(text, lt))
}

/// The line of an XML parser's message, when it carries one (`line N` / `row N`, or a byte
/// `position N`).
fn line_from_message(text: &str, msg: &str) -> Option<usize> {
    let lower = msg.to_lowercase();
    for key in ["line ", "row "] {
        if let Some(i) = lower.find(key) {
            let digits: String = lower[i + key.len()..]
                .chars()
                .take_while(char::is_ascii_digit)
                .collect();
            if let Ok(n) = digits.parse::<usize>() {
                // Some parsers count rows from 0.
                return Some(if key == "row " { n + 1 } else { n });
            }
        }
    }
    if let Some(i) = lower.find("position ") {
        let digits: String = lower[i + 9..].chars().take_while(char::is_ascii_digit).collect();
        if let Ok(pos) = digits.parse::<usize>() {
            let pos = pos.min(text.len());
            return Some(text.as_bytes()[..pos].iter().filter(|&&b| b == b'\n').count() + 1);
        }
    }
    None
}
