//! The joint laws of URDF arms against the equation of motion assembled by hand: for random
//! states, forces and gains, `JointLaw::acceleration` equals the `θ̈` solved with the explicit inverse of
//! `M_θ = JᵀM_xJ + P M_n P` and `Jᵀ F − D_θ θ̇ − (K_θ θₑ or K'_θ Xₑ) − P (D_n P θ̇ + K_n P θₑ)`,
//! with `(M_θ, D_θ, K_θ | K'_θ)` from `map_to_joint` and `P = I − Jᵀ(J Jᵀ)⁻¹J` from an explicit
//! inverse, to 1e-9 relative (or round-off times the condition number of `M_θ`).
//!
//! The law solves without forming `M_θ` where it can (the orthonormal form from the factor of
//! `J Jᵀ`: a square arm, or a redundant one with a scalar `M_n`), and assembles and factors it
//! otherwise (a non-scalar `M_n`): the UR5, the Panda with `M_n = m I` and the Panda with a
//! diagonal `M_n` cover both, for SMM, CCT and LDMM.

use super::common::{panda, ur5, ur5_q0};
use impmap::law::nullspace::NullSpaceGains;
use impmap::law::JointLaw;
use impmap::mapping::{map_to_joint, JointStiffness, Method};
use impmap::robot::{Chain, SerialChain};
use impmap::{CartesianGains, CartesianImpedance, Error, Matrix, Vector};
use proptest::prelude::*;
use std::sync::OnceLock;

fn panda_q0() -> Vector<7> {
    Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8])
}

fn panda_chain() -> &'static Chain<7> {
    static C: OnceLock<Chain<7>> = OnceLock::new();
    C.get_or_init(|| panda().with_reference(&panda_q0()).unwrap())
}

fn ur5_chain() -> &'static Chain<6> {
    static C: OnceLock<Chain<6>> = OnceLock::new();
    C.get_or_init(ur5)
}

/// `L Lᵀ + floor·I` for a lower-triangular `L` filled row by row from `entries`, scaled by
/// `scale`: symmetric positive definite, with off-diagonal coupling.
fn spd(entries: &[f64], floor: f64, scale: f64) -> Matrix<6, 6> {
    let mut l = Matrix::<6, 6>::zeros();
    let mut k = 0;
    for i in 0..6 {
        for j in 0..=i {
            l[(i, j)] = entries[k];
            k += 1;
        }
    }
    (l * l.transpose() + Matrix::<6, 6>::identity() * floor) * scale
}

fn gains(m: &[f64], d: &[f64], k: &[f64]) -> CartesianGains<6> {
    CartesianGains::new(CartesianImpedance {
        mass: spd(m, 1.0, 1.0),
        damping: spd(d, 5.0, 10.0),
        stiffness: spd(k, 10.0, 30.0),
    })
    .expect("L Lᵀ + c I is symmetric positive definite")
}

/// Checks one state: the law's `θ̈` against the one solved from the assembled equation.
#[allow(clippy::too_many_arguments)]
fn check<const N: usize>(
    robot: &Chain<N>,
    method: Method,
    gains: CartesianGains<6>,
    ns: Option<NullSpaceGains<N>>,
    q0: Vector<N>,
    q: Vector<N>,
    qd: Vector<N>,
    f: Vector<6>,
) -> Result<(), TestCaseError>
where
    Chain<N>: SerialChain<N, 6>,
{
    let law = match ns {
        Some(ns) => JointLaw::redundant(method, robot, gains, ns, q0),
        None => JointLaw::new(method, robot, gains, q0),
    }
    .expect("the equilibrium is regular");
    let qdd_law = match law.acceleration(&q, &qd, &f) {
        Ok(a) => a,
        // A random state near a singularity: the law refuses it, as it should; nothing to compare.
        Err(Error::Singular { .. }) => return Err(TestCaseError::reject("singular state")),
        Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
    };

    let kin = robot.kinematic_state(&q, &qd, &f);
    let imp = map_to_joint(method, &kin, gains.impedance());
    let j = kin.j;
    let e = q - q0;
    let drive = j.transpose() * f;
    let damping = imp.damping * qd;
    let spring = match imp.stiffness {
        JointStiffness::Joint(k) => k * e,
        JointStiffness::Quasi(k) => k * robot.task_error(&kin.x, law.equilibrium_task()),
    };
    let mut mass = imp.mass;
    let mut null = Vector::<N>::zeros();
    if let Some(ns) = ns {
        let jjt_inv = (j * j.transpose()).try_inverse().expect("J Jᵀ is invertible");
        let p = Matrix::<N, N>::identity() - j.transpose() * jjt_inv * j;
        mass += p * ns.mass() * p;
        null = p * (ns.damping() * (p * qd) + ns.stiffness() * (p * e));
    }
    let inv = mass.try_inverse().expect("M_θ is invertible at a regular state");
    let solve = |v: Vector<N>| inv * v;
    let qdd_hand = solve(drive - damping - spring - null);
    let scale = solve(drive).norm() + solve(damping).norm() + solve(spring).norm() + solve(null).norm();
    let cond = mass.norm() * inv.norm();
    let tol = 1e-9_f64.max(1e-13 * cond);
    let err = (qdd_law - qdd_hand).norm();
    prop_assert!(
        err <= tol * scale.max(f64::MIN_POSITIVE),
        "{method}: law θ̈ = {qdd_law:?}, assembled θ̈ = {qdd_hand:?}, error {err:e} vs scale {scale:e} (cond {cond:e})"
    );
    Ok(())
}

fn method() -> impl Strategy<Value = Method> {
    prop_oneof![Just(Method::Smm), Just(Method::Cct), Just(Method::Ldmm)]
}
fn offset() -> impl Strategy<Value = f64> {
    -0.4..0.4f64
}
fn rate() -> impl Strategy<Value = f64> {
    -2.0..2.0f64
}
fn wrench() -> impl Strategy<Value = [f64; 6]> {
    [
        -40.0..40.0f64,
        -40.0..40.0,
        -40.0..40.0,
        -4.0..4.0,
        -4.0..4.0,
        -4.0..4.0,
    ]
}
fn entries() -> impl Strategy<Value = [f64; 21]> {
    prop::array::uniform21(-2.0..2.0f64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn ur5_law_is_its_assembled_equation(
        method in method(),
        dq0 in prop::array::uniform6(offset()),
        dq in prop::array::uniform6(offset()),
        qd in prop::array::uniform6(rate()),
        f in wrench(),
        m in entries(), d in entries(), k in entries(),
    ) {
        let q0 = ur5_q0() + Vector::<6>::from(dq0) * 0.25;
        let q = q0 + Vector::<6>::from(dq);
        check(ur5_chain(), method, gains(&m, &d, &k), None, q0, q, Vector::from(qd), Vector::from(f))?;
    }

    #[test]
    fn panda_law_with_scalar_null_space_mass_is_its_assembled_equation(
        method in method(),
        dq in prop::array::uniform7(offset()),
        qd in prop::array::uniform7(rate()),
        f in wrench(),
        m in entries(), d in entries(), k in entries(),
        ns in (0.05..2.0f64, 0.0..20.0f64, 0.0..50.0f64),
    ) {
        let ns = NullSpaceGains::scalar(ns.0, ns.1, ns.2).unwrap();
        let q = panda_q0() + Vector::<7>::from(dq);
        check(panda_chain(), method, gains(&m, &d, &k), Some(ns), panda_q0(), q, Vector::from(qd), Vector::from(f))?;
    }

    #[test]
    fn panda_law_with_diagonal_null_space_mass_is_its_assembled_equation(
        method in method(),
        dq in prop::array::uniform7(offset()),
        qd in prop::array::uniform7(rate()),
        f in wrench(),
        m in entries(), d in entries(), k in entries(),
        ns_m in prop::array::uniform7(0.05..2.0f64),
        ns_d in prop::array::uniform7(0.0..20.0f64),
    ) {
        let ns = NullSpaceGains::diagonal(ns_m, ns_d, [10.0; 7]).unwrap();
        prop_assume!(ns.mass_scalar().is_none());
        let q = panda_q0() + Vector::<7>::from(dq);
        check(panda_chain(), method, gains(&m, &d, &k), Some(ns), panda_q0(), q, Vector::from(qd), Vector::from(f))?;
    }
}
