//! URDF chains on the command line: `impmap kinematics` (X, J, J̇, K_g at one state) and
//! `impmap map --urdf` (every method's joint impedance at one state). The chain's joint count
//! is chosen at run time; everything below the `with_chain!` dispatch is const-generic.

use crate::cli::{AngleUnit, ChainArgs, KinematicsArgs, MapArgs, TaskKind};
use crate::error::{AppError, AppResult};
use crate::record::rows;
use impmap::mapping::{map_to_joint, JointStiffness, Method};
use impmap::robot::{
    chain_from_urdf_file, AnyChain, Chain, ChainSelection, JointKind, KinematicState, Pose, SerialChain,
};
use impmap::{with_chain, CartesianGains, CartesianImpedance, Matrix, Vector};
use serde_json::{json, Value};

/// A comma-separated list of finite numbers given to `flag`.
fn parse_list(flag: &str, text: &str) -> AppResult<Vec<f64>> {
    text.split(',')
        .map(|t| {
            let t = t.trim();
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(v) => Err(AppError::Usage(format!("{flag}: `{v}` is not a finite number"))),
                Err(_) => Err(AppError::Usage(format!(
                    "{flag}: `{t}` is not a number (expected a comma-separated list)"
                ))),
            }
        })
        .collect()
}

/// `JOINT=VALUE` pairs of `--lock` [rad or m].
fn parse_locks(items: &[String]) -> AppResult<Vec<(String, f64)>> {
    items
        .iter()
        .map(|it| {
            let (name, value) = it.split_once('=').ok_or_else(|| {
                AppError::Usage(format!(
                    "--lock `{it}`: expected JOINT=VALUE, e.g. --lock panda_finger_joint1=0"
                ))
            })?;
            let v = parse_list("--lock", value)?;
            match v.as_slice() {
                [x] => Ok((name.trim().to_owned(), *x)),
                _ => Err(AppError::Usage(format!(
                    "--lock `{it}`: expected one value after `=`"
                ))),
            }
        })
        .collect()
}

/// The chain `args` names, compiled for its joint count.
///
/// # Errors
/// [`AppError::Usage`] for a missing `--urdf` or `--tip` or a malformed `--lock`;
/// [`AppError::Urdf`] for everything the URDF reader refuses.
pub fn load_chain(args: &ChainArgs) -> AppResult<AnyChain> {
    let urdf = args
        .urdf
        .as_ref()
        .ok_or_else(|| AppError::Usage("--urdf FILE is required".into()))?;
    let tip = args
        .tip
        .as_ref()
        .ok_or_else(|| AppError::Usage("--tip LINK is required with --urdf".into()))?;
    let sel = ChainSelection {
        base: args.base.clone(),
        tip: tip.clone(),
        lock: parse_locks(&args.lock)?,
    };
    let spec = chain_from_urdf_file(urdf, &sel).map_err(AppError::Urdf)?;
    Ok(AnyChain::new(&spec)?)
}

/// `values` for the chain's `N` joints: the count must match; revolute entries are converted
/// from `unit` to radians.
fn joint_vector<const N: usize>(
    c: &Chain<N>,
    flag: &str,
    values: &[f64],
    unit: AngleUnit,
) -> AppResult<Vector<N>> {
    if values.len() != N {
        return Err(AppError::Usage(format!(
            "{flag} has {} values; the chain from `{}` to `{}` has {N} moving joints ({})",
            values.len(),
            c.base_name(),
            c.tip_name(),
            c.joint_names().join(", ")
        )));
    }
    let mut v = Vector::<N>::zeros();
    for i in 0..N {
        v[i] = match c.joint_kinds()[i] {
            JointKind::Revolute => values[i] * unit.to_rad(),
            JointKind::Prismatic => values[i],
        };
    }
    Ok(v)
}

/// `(q, qd, q0)` of `args` for the chain; `qd` defaults to zero, `q0` to none.
fn joint_state<const N: usize>(
    c: &Chain<N>,
    args: &ChainArgs,
) -> AppResult<(Vector<N>, Vector<N>, Option<Vector<N>>)> {
    let q_text = args
        .q
        .as_ref()
        .ok_or_else(|| AppError::Usage("--q Q1,Q2,... is required with --urdf".into()))?;
    let unit = args.unit.unwrap_or(AngleUnit::Rad);
    let q = joint_vector(c, "--q", &parse_list("--q", q_text)?, unit)?;
    within_limits(c, &q)?;
    let qd = match &args.qd {
        Some(t) => joint_vector(c, "--qd", &parse_list("--qd", t)?, unit)?,
        None => Vector::zeros(),
    };
    let q0 = match &args.q0 {
        Some(t) => Some(joint_vector(c, "--q0", &parse_list("--q0", t)?, unit)?),
        None => None,
    };
    Ok((q, qd, q0))
}

/// Every joint position of `--q` within its URDF limits (to 1e-12, as a scenario's
/// equilibrium).
///
/// # Errors
/// [`AppError::Usage`] naming the first joint outside, its value and its limits.
fn within_limits<const N: usize>(c: &Chain<N>, q: &Vector<N>) -> AppResult<()> {
    for (i, l) in c.joint_limits().iter().enumerate() {
        if !(q[i] >= l.lower - 1e-12 && q[i] <= l.upper + 1e-12) {
            let unit = match c.joint_kinds()[i] {
                JointKind::Revolute => "rad",
                JointKind::Prismatic => "m",
            };
            return Err(AppError::Usage(format!(
                "--q: joint `{}` at {} {unit} is outside its URDF limits [{}, {}] {unit}",
                c.joint_names()[i],
                q[i],
                l.lower,
                l.upper
            )));
        }
    }
    Ok(())
}

/// Refuses a state whose kinematics overflowed: `p` or any entry of `J`, `J̇` or `K_g` not
/// finite (URDF lengths are capped, but joint values and wrenches can still be too large).
///
/// # Errors
/// [`AppError::Usage`] quoting the tip position.
fn finite_state<const N: usize, const M: usize, P>(
    p: &Vector<3>,
    kin: &KinematicState<N, M, P>,
) -> AppResult<()> {
    let mut all = p
        .iter()
        .chain(kin.j.iter())
        .chain(kin.j_dot.iter())
        .chain(kin.k_g.iter());
    if all.all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(AppError::Usage(format!(
            "the kinematics at this state are not finite (p = {:?} m); the joint values, the wrench or the URDF's lengths are too large",
            p.as_slice()
        )))
    }
}

/// The wrench of `--wrench` with `m` entries (6, or 3 for a position task); zero by default.
fn wrench<const M: usize>(args: &ChainArgs) -> AppResult<Vector<M>> {
    match &args.wrench {
        None => Ok(Vector::zeros()),
        Some(t) => {
            let v = parse_list("--wrench", t)?;
            if v.len() != M {
                return Err(AppError::Usage(format!(
                    "--wrench has {} values; expected {M} ({})",
                    v.len(),
                    if M == 6 {
                        "FX,FY,FZ [N], MX,MY,MZ [N·m]"
                    } else {
                        "FX,FY,FZ [N] for a position task"
                    }
                )));
            }
            Ok(Vector::<M>::from_column_slice(&v))
        }
    }
}

/// The chain normalised at `q0` when given.
fn referenced<const N: usize>(c: &Chain<N>, q0: Option<Vector<N>>) -> AppResult<Chain<N>> {
    Ok(match q0 {
        Some(q0) => c.clone().with_reference(&q0)?,
        None => c.clone(),
    })
}

/// A matrix as aligned text rows, each prefixed by `indent`.
fn matrix_text<const R: usize, const C: usize>(m: &Matrix<R, C>, indent: &str) -> String {
    let cells: Vec<Vec<String>> = (0..R)
        .map(|r| (0..C).map(|c| format!("{:.9}", m[(r, c)])).collect())
        .collect();
    let w = cells.iter().flatten().map(String::len).max().unwrap_or(0);
    let mut s = String::new();
    for row in cells {
        s.push_str(indent);
        let line: Vec<String> = row.iter().map(|c| format!("{c:>w$}")).collect();
        s.push_str(&line.join("  "));
        s.push('\n');
    }
    s
}

fn kinematics_of<const N: usize>(c: &Chain<N>, args: &KinematicsArgs) -> AppResult<String> {
    let (q, qd, q0) = joint_state(c, &args.chain)?;
    let w = wrench::<6>(&args.chain)?;
    let c = referenced(c, q0)?;
    let mut kin = KinematicState::<N, 6, Pose>::default();
    c.kinematics_into(&q, &qd, &w, &mut kin);
    finite_state(&kin.x.position, &kin)?;
    let measure = SerialChain::<N, 6>::singularity_measure(&c, &kin.j);
    let normalised = c.singularity_normalised()[0];
    if args.json {
        let v = json!({
            "base": c.base_name(),
            "tip": c.tip_name(),
            "locked": c.locked_joints().iter().map(|(n, v)| json!({"joint": n, "value": v})).collect::<Vec<Value>>(),
            "joint_names": c.joint_names(),
            "q": q.as_slice(),
            "qd": qd.as_slice(),
            "wrench": w.as_slice(),
            "p": kin.x.position.as_slice(),
            "R": rows(&kin.x.rotation),
            "J": rows(&kin.j),
            "J_dot": rows(&kin.j_dot),
            "K_g": rows(&kin.k_g),
            "singularity_measure": measure,
            "singularity_reference": if normalised { Some(c.reference().as_slice().to_vec()) } else { None },
            "length_scale": c.length_scale(),
            "conventions": "LOCAL_WORLD_ALIGNED: J rows [v; w] in base axes at the tip origin; J_dot = dJ/dt; K_g[i][k] = d(J^T w)_i/dq_k; SI units",
        });
        return crate::commands::pretty_json(&v);
    }
    let mut out = format!(
        "{} → {}: {N} moving joints ({}){}\n",
        c.base_name(),
        c.tip_name(),
        c.joint_names().join(", "),
        if c.locked_joints().is_empty() {
            String::new()
        } else {
            let l: Vec<String> = c
                .locked_joints()
                .iter()
                .map(|(n, v)| format!("{n}={v}"))
                .collect();
            format!("; locked {}", l.join(", "))
        }
    );
    out += &format!(
        "θ = {:?} [rad|m], θ̇ = {:?}, w = {:?} [N, N·m]\n\n",
        q.as_slice(),
        qd.as_slice(),
        w.as_slice()
    );
    let p = kin.x.position;
    out += &format!(
        "p [m] (tip origin, base frame)\n    {:.9}  {:.9}  {:.9}\n",
        p[0], p[1], p[2]
    );
    out += "R = base_R_tip\n";
    out += &matrix_text(&kin.x.rotation, "    ");
    out += "J (6×N; rows vx vy vz [m/s], wx wy wz [rad/s] per unit θ̇)\n";
    out += &matrix_text(&kin.j, "    ");
    out += "J̇ = dJ/dt\n";
    out += &matrix_text(&kin.j_dot, "    ");
    out += "K_g = ∂(Jᵀw)/∂θ (row: torque, column: joint) [N·m/rad]\n";
    out += &matrix_text(&kin.k_g, "    ");
    out += &format!(
        "singularity measure σ_min(diag(I/L, I) J){} = {measure:.6} (L = {:.4} m)\n",
        if normalised {
            " / its value at the reference"
        } else {
            ", not normalised"
        },
        c.length_scale()
    );
    Ok(out)
}

/// `impmap kinematics`.
///
/// # Errors
/// [`AppError::Usage`] for a wrong count of values or a malformed list; [`AppError::Urdf`]
/// for an unknown link or joint or a refused file.
pub fn kinematics(args: &KinematicsArgs) -> AppResult<String> {
    let chain = load_chain(&args.chain)?;
    with_chain!(&chain, c, _N => kinematics_of(c, args))
}

/// Cartesian gains of `--mass`, `--damping`, `--stiffness` for an `M`-dimensional task.
fn gains<const M: usize>(args: &MapArgs) -> AppResult<CartesianGains<M>> {
    let one = |flag: &str, v: &Option<String>| -> AppResult<Matrix<M, M>> {
        let t = v.as_ref().ok_or_else(|| {
            AppError::Usage(format!(
                "{flag} is required with --urdf: {M} values (the diagonal) or {} (row by row)",
                M * M
            ))
        })?;
        let v = parse_list(flag, t)?;
        if v.len() == M {
            Ok(Matrix::<M, M>::from_diagonal(&Vector::<M>::from_column_slice(&v)))
        } else if v.len() == M * M {
            Ok(Matrix::<M, M>::from_row_slice(&v))
        } else {
            Err(AppError::Usage(format!(
                "{flag} has {} values; a {M}-D task takes {M} (the diagonal) or {} (row by row)",
                v.len(),
                M * M
            )))
        }
    };
    let imp = CartesianImpedance {
        mass: one("--mass", &args.mass)?,
        damping: one("--damping", &args.damping)?,
        stiffness: one("--stiffness", &args.stiffness)?,
    };
    CartesianGains::new(imp).map_err(|e| AppError::Usage(format!("{}: {e}", gain_flag(&e))))
}

fn gain_flag(e: &impmap::Error) -> &'static str {
    match e.field().map(impmap::FieldPath::leaf) {
        Some("mass") => "--mass",
        Some("damping") => "--damping",
        _ => "--stiffness",
    }
}

fn map_of<const N: usize, const M: usize>(c: &Chain<N>, args: &MapArgs) -> AppResult<String>
where
    Chain<N>: SerialChain<N, M>,
{
    let (q, qd, q0) = joint_state(c, &args.chain)?;
    let w = wrench::<M>(&args.chain)?;
    let g = gains::<M>(args)?;
    let c = referenced(c, q0)?;
    let kin = SerialChain::<N, M>::kinematic_state(&c, &q, &qd, &w);
    finite_state(&c.pose(&q).position, &kin)?;
    let measure = SerialChain::<N, M>::singularity_measure(&c, &kin.j);
    let maps: Vec<(Method, impmap::mapping::JointImpedance<N, M>)> = Method::ALL
        .iter()
        .map(|&m| (m, map_to_joint(m, &kin, g.impedance())))
        .collect();
    let task = if M == 6 { "pose" } else { "position" };
    if args.json {
        let methods = crate::commands::models_json(&maps);
        let v = json!({
            "base": c.base_name(),
            "tip": c.tip_name(),
            "task": task,
            "joint_names": c.joint_names(),
            "q": q.as_slice(),
            "qd": qd.as_slice(),
            "wrench": w.as_slice(),
            "jacobian": rows(&kin.j),
            "singularity_measure": measure,
            "models": methods.clone(),
            // Deprecated alias of `models`, kept for one release.
            "methods": methods,
        });
        return crate::commands::pretty_json(&v);
    }
    let mut out = format!(
        "{} → {} ({task} task, {N} joints: {}), θ = {:?}, θ̇ = {:?}, w = {:?}: singularity measure {measure:.4}\n",
        c.base_name(),
        c.tip_name(),
        c.joint_names().join(", "),
        q.as_slice(),
        qd.as_slice(),
        w.as_slice()
    );
    if N > M {
        out += "note: the chain is redundant (more joints than task coordinates): M_θ = JᵀM_xJ is singular without a null-space term\n";
    }
    for (m, imp) in &maps {
        out += &format!("\n{}\n", m.label());
        out += "  M_θ = JᵀM_xJ [kg·m²]\n";
        out += &matrix_text(&imp.mass, "    ");
        out += if *m == Method::Ldmm {
            "  D_θ = JᵀD_xJ + JᵀM_xJ̇ [N·m·s/rad]\n"
        } else {
            "  D_θ = JᵀD_xJ [N·m·s/rad]\n"
        };
        out += &matrix_text(&imp.damping, "    ");
        match &imp.stiffness {
            JointStiffness::Joint(k) => {
                out += if *m == Method::Cct {
                    "  K_θ = JᵀK_xJ + K_g [N·m/rad]\n"
                } else {
                    "  K_θ = JᵀK_xJ [N·m/rad]\n"
                };
                out += &matrix_text(k, "    ");
            }
            JointStiffness::Quasi(k) => {
                out += "  K'_θ = JᵀK_x (acts on the task deviation) [N, N·m]\n";
                out += &matrix_text(k, "    ");
            }
        }
    }
    Ok(out)
}

/// `impmap map --urdf …`.
///
/// # Errors
/// As [`kinematics`], and [`AppError::Usage`] for missing or invalid gains.
pub fn map(args: &MapArgs) -> AppResult<String> {
    let chain = load_chain(&args.chain)?;
    match args.task {
        TaskKind::Pose => with_chain!(&chain, c, N => map_of::<N, 6>(c, args)),
        TaskKind::Position => with_chain!(&chain, c, N => map_of::<N, 3>(c, args)),
    }
}
