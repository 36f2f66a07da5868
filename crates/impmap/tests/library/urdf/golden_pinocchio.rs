//! The shipped robots (UR5, Panda, xArm 7, FUM SCARA) and a mixed revolute/prismatic chain
//! against Pinocchio's values in LOCAL_WORLD_ALIGNED: p, R, J, J̇ and the exact K_g to 1e-12;
//! K_g against Pinocchio-side Richardson differences of Jᵀw to 1e-9.

use super::common::{fixture, fixture_chain, rows_of, vec_of};
use impmap::robot::{Chain, KinematicState, Pose};
use impmap::{with_chain, Vector};
use serde_json::Value;

fn max_abs_diff(a: &[Vec<f64>], b: impl Fn(usize, usize) -> f64) -> f64 {
    let mut m: f64 = 0.0;
    for (i, row) in a.iter().enumerate() {
        for (k, v) in row.iter().enumerate() {
            m = m.max((v - b(i, k)).abs());
        }
    }
    m
}

fn check_state<const N: usize>(chain: &Chain<N>, st: &Value, name: &str, idx: usize) {
    let q = Vector::<N>::from_iterator(vec_of(&st["q"]));
    let qd = Vector::<N>::from_iterator(vec_of(&st["qd"]));
    let w = Vector::<6>::from_iterator(vec_of(&st["wrench"]));
    let mut kin = KinematicState::<N, 6, Pose>::default();
    chain.kinematics_into(&q, &qd, &w, &mut kin);
    let p = vec_of(&st["p"]);
    let dp = (0..3)
        .map(|r| (p[r] - kin.x.position[r]).abs())
        .fold(0.0, f64::max);
    let dr = max_abs_diff(&rows_of(&st["R"]), |i, k| kin.x.rotation[(i, k)]);
    let dj = max_abs_diff(&rows_of(&st["J"]), |i, k| kin.j[(i, k)]);
    let djd = max_abs_diff(&rows_of(&st["J_dot"]), |i, k| kin.j_dot[(i, k)]);
    let tag = format!("{name} state {idx}");
    assert!(dp <= 1e-12, "{tag}: p differs by {dp:e}");
    assert!(dr <= 1e-12, "{tag}: R differs by {dr:e}");
    assert!(dj <= 1e-12, "{tag}: J differs by {dj:e}");
    assert!(djd <= 1e-12, "{tag}: J_dot differs by {djd:e}");
    if st.get("K_g").is_some() {
        let dk = max_abs_diff(&rows_of(&st["K_g"]), |i, k| kin.k_g[(i, k)]);
        assert!(dk <= 1e-12, "{tag}: K_g differs from the exact formula by {dk:e}");
    }
    let dkf = max_abs_diff(&rows_of(&st["K_g_fd"]), |i, k| kin.k_g[(i, k)]);
    assert!(dkf <= 1e-9, "{tag}: K_g differs from the differences by {dkf:e}");
    // The Hessian path (trait default J̇ and K_g) agrees with the one-pass formulas.
    let mut h = [impmap::Matrix::<6, N>::zeros(); N];
    chain.hessian6_into(&q, &mut h);
    let jd = impmap::robot::jacobian_dot_from_hessian(&h, &qd);
    let kg = impmap::robot::geometric_stiffness_from_hessian(&h, &w);
    assert!((jd - kin.j_dot).amax() <= 1e-13, "{tag}: Hessian J̇ disagrees");
    assert!((kg - kin.k_g).amax() <= 1e-12, "{tag}: Hessian K_g disagrees");
}

fn check_robot(name: &str, expected_dof: usize) {
    let fx = fixture(name);
    let chain = fixture_chain(&fx);
    assert_eq!(chain.dof(), expected_dof, "{name}: joint count");
    let names: Vec<String> = fx["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_owned())
        .collect();
    assert_eq!(chain.joint_names(), names.as_slice(), "{name}: joint order");
    let states = fx["states"].as_array().unwrap();
    assert!(states.len() >= 20, "{name}: only {} states", states.len());
    with_chain!(&chain, c, _N => {
        for (i, st) in states.iter().enumerate() {
            check_state(c, st, name, i);
        }
    });
}

#[test]
fn ur5_matches_pinocchio() {
    check_robot("ur5", 6);
}

#[test]
fn panda_to_hand_tcp_with_locked_fingers_matches_pinocchio() {
    check_robot("panda", 7);
}

#[test]
fn xarm7_matches_pinocchio() {
    check_robot("xarm7", 7);
}

#[test]
fn fum_scara_urdf_matches_pinocchio() {
    check_robot("fum_scara", 2);
}

#[test]
fn mixed_revolute_prismatic_chain_matches_pinocchio() {
    check_robot("good_mixed", 6);
}

#[test]
fn moments_make_k_g_asymmetric_and_a_transposed_k_g_would_fail() {
    // With moments K_g is not symmetric, so the row/column convention is observable.
    let fx = fixture("ur5");
    let chain = fixture_chain(&fx);
    let st = &fx["states"][3];
    with_chain!(&chain, c, N => {
        let q = Vector::<N>::from_iterator(vec_of(&st["q"]));
        let w = Vector::<6>::from_iterator(vec_of(&st["wrench"]));
        let mut kin = KinematicState::<N, 6, Pose>::default();
        c.kinematics_into(&q, &Vector::zeros(), &w, &mut kin);
        let asym = (kin.k_g - kin.k_g.transpose()).amax();
        assert!(asym > 1e-3, "K_g with moments should be asymmetric, got {asym:e}");
        let fd = rows_of(&st["K_g_fd"]);
        let transposed = max_abs_diff(&fd, |i, k| kin.k_g[(k, i)]);
        assert!(transposed > 1e-3, "a transposed K_g must not match: {transposed:e}");
        // The force part alone is symmetric.
        let wf = Vector::<6>::new(w[0], w[1], w[2], 0.0, 0.0, 0.0);
        c.kinematics_into(&q, &Vector::zeros(), &wf, &mut kin);
        assert!((kin.k_g - kin.k_g.transpose()).amax() < 1e-12);
    });
}
