//! Random serial chains, written as URDF text with mixed revolute, continuous, prismatic and
//! fixed joints, random axes and origins: J against central differences of the forward
//! kinematics (orientation through the rotation's log), J̇ against differences of J along θ̇,
//! and K_g against differences of Jᵀw.

use impmap::robot::{chain_from_urdf_str, so3, AnyChain, Chain, ChainSelection, KinematicState, Pose};
use impmap::{with_chain, Matrix, Vector};
use proptest::prelude::*;

#[derive(Debug, Clone)]
struct JointDraw {
    kind: u8, // 0 revolute, 1 continuous, 2 prismatic, 3 fixed
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
}

fn joint() -> impl Strategy<Value = JointDraw> {
    (
        0u8..4,
        prop::array::uniform3(-0.4f64..0.4),
        prop::array::uniform3(-3.0f64..3.0),
        prop::array::uniform3(-1.0f64..1.0),
    )
        .prop_filter("axis must not be tiny", |(_, _, _, a)| {
            (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt() > 0.2
        })
        .prop_map(|(kind, xyz, rpy, axis)| JointDraw { kind, xyz, rpy, axis })
}

fn urdf(joints: &[JointDraw]) -> String {
    let mut s = String::from("<robot name=\"random\">\n<link name=\"l0\"/>\n");
    for (i, j) in joints.iter().enumerate() {
        let ty = ["revolute", "continuous", "prismatic", "fixed"][j.kind as usize];
        s += &format!(
            "<link name=\"l{}\"/>\n<joint name=\"j{i}\" type=\"{ty}\"><parent link=\"l{i}\"/><child link=\"l{}\"/>\
             <origin xyz=\"{:?} {:?} {:?}\" rpy=\"{:?} {:?} {:?}\"/><axis xyz=\"{:?} {:?} {:?}\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"2\"/></joint>\n",
            i + 1,
            i + 1,
            j.xyz[0], j.xyz[1], j.xyz[2], j.rpy[0], j.rpy[1], j.rpy[2], j.axis[0], j.axis[1], j.axis[2]
        );
    }
    s + "</robot>\n"
}

fn pose_fd<const N: usize>(c: &Chain<N>, q: &Vector<N>, dq: &Vector<N>, h: f64) -> Vector<6> {
    let a = c.pose(&(q + dq * h));
    let b = c.pose(&(q - dq * h));
    let dp = (a.position - b.position) / (2.0 * h);
    let dr = so3::log(&(a.rotation * b.rotation.transpose())) / (2.0 * h);
    Vector::<6>::new(dp[0], dp[1], dp[2], dr[0], dr[1], dr[2])
}

fn check<const N: usize>(c: &Chain<N>, qv: &[f64], qdv: &[f64], wv: &[f64; 6]) -> Result<(), TestCaseError> {
    let q = Vector::<N>::from_iterator(qv.iter().copied());
    let qd = Vector::<N>::from_iterator(qdv.iter().copied());
    let w = Vector::<6>::from_column_slice(wv);
    let mut kin = KinematicState::<N, 6, Pose>::default();
    c.kinematics_into(&q, &qd, &w, &mut kin);
    let h = 1e-6;
    for i in 0..N {
        let mut e = Vector::<N>::zeros();
        e[i] = 1.0;
        let fd = pose_fd(c, &q, &e, h);
        let err = (fd - kin.j.column(i)).amax();
        prop_assert!(err < 1e-7, "J column {i} off by {err:e}");
        // Column k of K_g: ∂(Jᵀw)/∂θₖ.
        let dk = (c.jacobian6(&(q + e * h)).tr_mul(&w) - c.jacobian6(&(q - e * h)).tr_mul(&w)) / (2.0 * h);
        let err = (dk - kin.k_g.column(i)).amax();
        prop_assert!(err < 1e-6, "K_g column {i} off by {err:e}");
    }
    let jd: Matrix<6, N> = (c.jacobian6(&(q + qd * h)) - c.jacobian6(&(q - qd * h))) / (2.0 * h);
    let err = (jd - kin.j_dot).amax();
    prop_assert!(err < 1e-7, "J_dot off by {err:e}");
    // The rotation stays a rotation.
    prop_assert!(so3::orthonormality_error(&kin.x.rotation) < 1e-13);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]
    #[test]
    fn derivatives_of_random_chains_match_finite_differences(
        joints in prop::collection::vec(joint(), 1..10),
        q in prop::collection::vec(-2.5f64..2.5, 7),
        qd in prop::collection::vec(-1.0f64..1.0, 7),
        w in prop::array::uniform6(-5.0f64..5.0),
    ) {
        let moving = joints.iter().filter(|j| j.kind != 3).count();
        prop_assume!((1..=7).contains(&moving));
        let text = urdf(&joints);
        let tip = format!("l{}", joints.len());
        let spec = chain_from_urdf_str(&text, "random.urdf", &ChainSelection::to_tip(&tip)).unwrap();
        prop_assert_eq!(spec.dof(), moving);
        let chain = AnyChain::new(&spec).unwrap();
        with_chain!(&chain, c, N => check(c, &q[..N], &qd[..N], &w)?);
    }
}
