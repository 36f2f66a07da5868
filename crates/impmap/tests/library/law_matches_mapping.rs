//! The joint laws of `law.rs` are the mappings of `mapping.rs` put into the equation of motion:
//! for random states, forces, equilibria and gains, `JointLaw::acceleration` equals the `θ̈`
//! solved from `M_θ θ̈ = Jᵀ F − D_θ θ̇ − (K_θ θₑ or K'_θ Xₑ)` with `(M_θ, D_θ, K_θ | K'_θ)`
//! from `map_to_joint`, to 1e-9 relative (or round-off times the condition number of `M_θ`,
//! when that is larger), for SMM, CCT and LDMM — on the planar 2R arm
//! (position task) and on a planar 3R arm with the pose task `(x, y, φ)`.

use impmap::law::JointLaw;
use impmap::mapping::{map_to_joint, JointStiffness, Method};
use impmap::robot::{PlanarArm, PlanarPoseArm, SerialChain};
use impmap::{CartesianGains, CartesianImpedance, Matrix, Vector};
use proptest::prelude::*;

/// `L Lᵀ + floor·I` for a lower-triangular `L` filled row by row from `entries`: symmetric
/// positive definite, with off-diagonal coupling.
fn spd<const M: usize>(entries: &[f64], floor: f64) -> Matrix<M, M> {
    let mut l = Matrix::<M, M>::zeros();
    let mut k = 0;
    for i in 0..M {
        for j in 0..=i {
            l[(i, j)] = entries[k];
            k += 1;
        }
    }
    l * l.transpose() + Matrix::<M, M>::identity() * floor
}

fn gains<const M: usize>(m: &[f64], d: &[f64], k: &[f64]) -> CartesianGains<M> {
    CartesianGains::new(CartesianImpedance {
        mass: spd(m, 1.0),
        damping: spd(d, 5.0),
        stiffness: spd(k, 10.0),
    })
    .expect("L Lᵀ + c I is symmetric positive definite")
}

/// Checks one state: the law's `θ̈` against the one solved from the mapping.
fn check<R, const N: usize, const M: usize>(
    robot: &R,
    method: Method,
    gains: CartesianGains<M>,
    q0: Vector<N>,
    q: Vector<N>,
    qd: Vector<N>,
    f: Vector<M>,
) -> Result<(), TestCaseError>
where
    R: SerialChain<N, M>,
{
    let law = JointLaw::new(method, robot, gains, q0).expect("the equilibrium is regular");
    let qdd_law = law.acceleration(&q, &qd, &f).expect("the state is regular");

    let kin = robot.kinematic_state(&q, &qd, &f);
    let imp = map_to_joint(method, &kin, gains.impedance());
    let drive = kin.j.transpose() * f;
    let damping = imp.damping * qd;
    let spring = match imp.stiffness {
        JointStiffness::Joint(k) => k * (q - q0),
        JointStiffness::Quasi(k) => k * robot.task_error(&kin.x, law.equilibrium_task()),
    };
    let inv = imp
        .mass
        .try_inverse()
        .expect("M_θ is invertible at a regular state");
    let qdd_map = inv * (drive - damping - spring);
    // Relative to the size of the terms being summed, so that a near-cancellation is judged
    // against the numbers that cancel.
    let scale = (inv * drive).norm() + (inv * damping).norm() + (inv * spring).norm();
    let err = (qdd_law - qdd_map).norm();
    // The two sides solve with M_θ in different orders of operations (the law, for a square
    // task, through the Cholesky factor of J Jᵀ, never forming M_θ), so they may differ by
    // round-off times its condition number (Frobenius estimate, an upper bound of the 2-norm
    // one): 1e-9 relative, or 1e-12 (about 10⁴ units in the last place) times the condition
    // number, whichever is larger. A random 3R case at cond 3.9e4 differed by 1.4e-13 · cond.
    // A formula off by 0.1 % is still caught up to cond 1e6, beyond the elbows drawn here.
    let cond = imp.mass.norm() * inv.norm();
    let tol = 1e-9_f64.max(1e-12 * cond);
    prop_assert!(
        err <= tol * scale.max(f64::MIN_POSITIVE),
        "{method}: law θ̈ = {qdd_law:?}, mapping θ̈ = {qdd_map:?}, error {err:e} vs scale {scale:e} (cond {cond:e})"
    );
    Ok(())
}

fn angle() -> impl Strategy<Value = f64> {
    -std::f64::consts::PI..std::f64::consts::PI
}
/// An elbow angle with `|sin θ₂| ≥ sin 0.3`, well away from the singularity.
fn elbow() -> impl Strategy<Value = f64> {
    prop_oneof![
        0.3..(std::f64::consts::PI - 0.3),
        -(std::f64::consts::PI - 0.3)..-0.3
    ]
}
fn rate() -> impl Strategy<Value = f64> {
    -3.0..3.0f64
}
fn force() -> impl Strategy<Value = f64> {
    -50.0..50.0f64
}
fn gain_entry() -> impl Strategy<Value = f64> {
    -10.0..10.0f64
}
fn method() -> impl Strategy<Value = Method> {
    prop_oneof![Just(Method::Smm), Just(Method::Cct), Just(Method::Ldmm)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn planar_2r_law_is_its_mapping(
        method in method(),
        l in [0.1..1.0f64, 0.1..1.0f64],
        q0 in (angle(), elbow()),
        q in (angle(), elbow()),
        qd in [rate(), rate()],
        f in [force(), force()],
        m in prop::array::uniform3(gain_entry()),
        d in prop::array::uniform3(gain_entry()),
        k in prop::array::uniform3(gain_entry()),
    ) {
        let arm = PlanarArm::new(l).unwrap();
        let (q0, q) = (Vector::<2>::new(q0.0, q0.1), Vector::<2>::new(q.0, q.1));
        check(&arm, method, gains::<2>(&m, &d, &k), q0, q, Vector::from(qd), Vector::from(f))?;
    }

    #[test]
    fn planar_3r_pose_law_is_its_mapping(
        method in method(),
        l in [0.1..1.0f64, 0.1..1.0f64, 0.05..0.5f64],
        q0 in (angle(), elbow(), angle()),
        q in (angle(), elbow(), angle()),
        qd in [rate(), rate(), rate()],
        f in (force(), force(), -5.0..5.0f64),
        m in prop::array::uniform6(gain_entry()),
        d in prop::array::uniform6(gain_entry()),
        k in prop::array::uniform6(gain_entry()),
    ) {
        let arm = PlanarPoseArm::new(PlanarArm::new(l).unwrap());
        let (q0, q) = (Vector::<3>::new(q0.0, q0.1, q0.2), Vector::<3>::new(q.0, q.1, q.2));
        let f = Vector::<3>::new(f.0, f.1, f.2);
        check(&arm, method, gains::<3>(&m, &d, &k), q0, q, Vector::from(qd), f)?;
    }
}
