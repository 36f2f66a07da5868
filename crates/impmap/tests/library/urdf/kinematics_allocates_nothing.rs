//! The hot path of a URDF chain allocates nothing: the full pose-task state, the position-task
//! state, the Jacobian, the Hessian, the singularity measure and the dynamics (RNEA, CRBA,
//! forward dynamics), for the 7-joint Panda; and a
//! clone of the chain (shared names) allocates nothing either. Also the degenerate chain of
//! one joint whose tip sits on its axis (a lone wrist): it is accepted, with the unit length.

use super::common::panda;
use crate::common::counting::allocations_in;
use impmap::robot::{chain_from_urdf_str, Chain, ChainSelection, KinematicState, Pose, SerialChain};
use impmap::{Matrix, Vector};

#[test]
fn panda_kinematics_allocate_nothing() {
    let panda = panda();
    let q = Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]);
    let qd = Vector::<7>::from_element(0.3);
    let w = Vector::<6>::new(1.0, 2.0, 3.0, 0.1, 0.2, 0.3);
    let mut k6 = KinematicState::<7, 6, Pose>::default();
    let mut k3 = KinematicState::<7, 3>::default();
    let mut h = [Matrix::<6, 7>::zeros(); 7];
    let mut sum = 0.0;
    let n = allocations_in(|| {
        for i in 0..100 {
            let qi = q * (1.0 + 1e-3 * i as f64);
            panda.kinematics_into(&qi, &qd, &w, &mut k6);
            SerialChain::<7, 3>::kinematic_state_into(
                &panda,
                &qi,
                &qd,
                &w.fixed_rows::<3>(0).into_owned(),
                &mut k3,
            );
            panda.hessian6_into(&qi, &mut h);
            sum += SerialChain::<7, 6>::singularity_measure(&panda, &k6.j);
            sum += SerialChain::<7, 3>::singularity_measure(&panda, &k3.j);
            let copy = panda.clone();
            sum += copy.jacobian6(&qi)[(0, 0)];
            sum += panda.inverse_dynamics(&qi, &qd, &qd, &impmap::robot::GRAVITY)[0];
            sum += panda.mass_matrix(&qi)[(0, 0)];
            sum += panda
                .forward_dynamics(&qi, &qd, &qd, &impmap::robot::GRAVITY)
                .unwrap()[3];
        }
    });
    assert_eq!(n, 0, "the kinematics allocated {n} times");
    assert!(sum.is_finite() && sum != 0.0);
}

#[test]
fn a_lone_wrist_with_no_length_is_accepted() {
    let text = r#"<robot name="w"><link name="a"/><link name="b"/>
        <joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>"#;
    let spec = chain_from_urdf_str(text, "w.urdf", &ChainSelection::to_tip("b")).unwrap();
    assert_eq!(spec.length_scale(), 1.0);
    let c = Chain::<1>::new(&spec).unwrap();
    let j = c.jacobian6(&Vector::<1>::new(0.4));
    assert_eq!(j.column(0).as_slice(), &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
}
