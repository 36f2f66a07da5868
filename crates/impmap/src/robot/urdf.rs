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

use super::chain::{joint_motion, ChainSpec, JointKind, JointLimits, JointSpec, MAX_JOINTS};
use super::inertia::BodyInertia;
use super::pose::Pose;
use super::so3;
use crate::{Matrix, Vector};
use std::collections::{HashMap, HashSet};
use std::fmt;
use std::path::Path;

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
/// # Errors
/// [`UrdfError`] for malformed XML; a missing base, tip or parent link; a tip not downstream
/// of the base; a floating, planar or spherical joint on the chain; a zero or non-finite axis
/// or origin; a `<mimic>` joint on the chain that is not locked; a locked joint that does not
/// exist or a non-finite lock value; more than [`MAX_JOINTS`] moving joints.
pub fn chain_from_urdf_str(text: &str, file: &str, sel: &ChainSelection) -> Result<ChainSpec, UrdfError> {
    let err = |line: Option<usize>, element: Option<String>, reason: String| UrdfError {
        file: file.to_owned(),
        line,
        element,
        reason,
    };
    let robot = urdf_rs::read_from_string(text).map_err(|e| {
        let msg = e.to_string();
        err(
            line_from_message(text, &msg),
            None,
            format!("not a valid URDF: {msg}"),
        )
    })?;
    let joint_line = |name: &str| line_of(text, "joint", name);
    let link_line = |name: &str| line_of(text, "link", name);

    let links: HashSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let mut parent_joint: HashMap<&str, usize> = HashMap::new();
    for (i, j) in robot.joints.iter().enumerate() {
        for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains(l.as_str()) {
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
    }
    let link_list = || {
        let mut v: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        v.sort_unstable();
        v.join(", ")
    };
    // A URDF is a tree: walking up from any link must reach a root within as many steps as
    // there are joints (a joint whose child is its own ancestor would loop forever).
    for l in &robot.links {
        let mut cur = l.name.as_str();
        let mut steps = 0;
        while let Some(&i) = parent_joint.get(cur) {
            steps += 1;
            if steps > robot.joints.len() {
                return Err(err(
                    joint_line(&robot.joints[i].name),
                    Some(format!("joint `{}`", robot.joints[i].name)),
                    format!("the joints form a loop through link `{cur}`; a URDF must be a tree"),
                ));
            }
            cur = robot.joints[i].parent.link.as_str();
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
        if !links.contains(l.as_str()) {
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
    // Locks: every named joint must exist, with a finite value.
    let mut locks: HashMap<&str, f64> = HashMap::new();
    for (name, v) in &sel.lock {
        if !robot.joints.iter().any(|j| &j.name == name) {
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
        }
        if !v.is_finite() {
            return Err(err(
                joint_line(name),
                Some(format!("joint `{name}`")),
                format!("lock value {v} is not finite"),
            ));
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
        let element = Some(format!("joint `{}`", j.name));
        let line = joint_line(&j.name);
        let (xyz, rpy) = (j.origin.xyz.0, j.origin.rpy.0);
        if xyz.iter().chain(rpy.iter()).any(|v| !v.is_finite()) {
            return Err(err(
                line,
                element,
                format!("its origin xyz={xyz:?} rpy={rpy:?} is not finite"),
            ));
        }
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
                return Err(err(
                    line,
                    element,
                    format!(
                        "a {} joint cannot be part of a serial chain (only revolute, continuous, prismatic and fixed)",
                        format!("{other:?}").to_lowercase()
                    ),
                ))
            }
        };
        let a = Vector::<3>::from(j.axis.xyz.0);
        let norm = a.norm();
        if !(a.iter().all(|v| v.is_finite()) && norm > 1e-12) {
            return Err(err(
                line,
                element,
                format!(
                    "its axis {:?} is zero or not finite; give a non-zero direction",
                    j.axis.xyz.0
                ),
            ));
        }
        let axis = a / norm;
        if let Some(&v) = locks.get(j.name.as_str()) {
            acc = placement.compose(&joint_motion(kind, &axis, v));
            owner.insert(j.child.link.as_str(), (joints.len().checked_sub(1), acc));
            continue;
        }
        if let Some(m) = &j.mimic {
            return Err(err(
                line,
                element,
                format!(
                    "it mimics joint `{}`; a mimic joint on the chain must be locked explicitly (e.g. --lock {}=0)",
                    m.joint, j.name
                ),
            ));
        }
        let l = &j.limit;
        let given = |v: f64| if v == 0.0 { f64::INFINITY } else { v };
        let no_limit_element = l.lower == 0.0 && l.upper == 0.0 && l.velocity == 0.0 && l.effort == 0.0;
        let limits = if no_limit_element {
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
        };
        if limits.lower.is_nan() || limits.upper.is_nan() || limits.lower > limits.upper {
            return Err(err(
                line,
                element,
                format!("its limits lower={} upper={} are not ordered", l.lower, l.upper),
            ));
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
                    let a = Vector::<3>::from(j.axis.xyz.0);
                    let unit = if a.norm() > 1e-12 { a / a.norm() } else { a };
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
                            if body.is_some() && !unmodelled.contains(&j.name) {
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

/// 1-based line of the `<tag … name="name"` element in `text`, if it can be found.
fn line_of(text: &str, tag: &str, name: &str) -> Option<usize> {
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
                    return Some(text[..lt].matches('\n').count() + 1);
                }
            }
            from = at + needle.len();
        }
    }
    None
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
