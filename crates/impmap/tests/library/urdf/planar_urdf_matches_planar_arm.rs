//! The FUM SCARA's planar part written as a URDF (`robots/fum-scara/fum_scara.urdf`) gives the
//! same X, J, J̇ and K_g as `PlanarArm::fum_scara()` on the task's rows, to 1e-14.

use super::common::repo;
use impmap::robot::{
    chain_from_urdf_file, Chain, ChainSelection, KinematicState, PlanarArm, Pose, SerialChain,
};
use impmap::Vector;

#[test]
fn scara_urdf_equals_planar_arm_on_the_xy_rows() {
    let spec = chain_from_urdf_file(
        &repo().join("robots/fum-scara/fum_scara.urdf"),
        &ChainSelection::to_tip("tool"),
    )
    .unwrap();
    let chain = Chain::<2>::new(&spec).unwrap();
    let arm = PlanarArm::fum_scara();
    let mut worst: f64 = 0.0;
    for (a, b, va, vb, fx, fy) in [
        (0.0, std::f64::consts::FRAC_PI_2, 0.3, -0.2, 3.0, -20.0),
        (-0.7, 2.2, 1.1, 0.4, -7.0, 2.5),
        (2.9, -1.0, -0.9, 0.8, 12.0, 11.0),
        (0.1, 0.05, 0.0, 1.0, -1.0, -1.0),
    ] {
        let q = Vector::<2>::new(a, b);
        let qd = Vector::<2>::new(va, vb);
        let f2 = Vector::<2>::new(fx, fy);
        let planar = arm.kinematic_state(&q, &qd, &f2);
        let mut kin = KinematicState::<2, 6, Pose>::default();
        chain.kinematics_into(&q, &qd, &Vector::<6>::new(fx, fy, 0.0, 0.0, 0.0, 0.0), &mut kin);
        for r in 0..2 {
            worst = worst.max((planar.x[r] - kin.x.position[r]).abs());
            for c in 0..2 {
                worst = worst.max((planar.j[(r, c)] - kin.j[(r, c)]).abs());
                worst = worst.max((planar.j_dot[(r, c)] - kin.j_dot[(r, c)]).abs());
                worst = worst.max((planar.k_g[(r, c)] - kin.k_g[(r, c)]).abs());
            }
        }
        // The rest of the pose task is the planar orientation: z rotation θ₁ + θ₂.
        assert!(kin.x.position[2].abs() < 1e-15);
        assert!((kin.j.row(5).sum() - 2.0).abs() < 1e-15);
    }
    assert!(worst <= 1e-14, "URDF and PlanarArm differ by {worst:e}");
}
