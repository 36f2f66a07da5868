//! The FUM SCARA's planar part written as a URDF (`robots/fum-scara/fum_scara.urdf`) gives the
//! same X, J, J̇ and K_g as `PlanarArm::fum_scara()` on the task's rows, to 1e-14.

use super::common::repo;
use impmap::robot::{
    chain_from_urdf_file, Chain, ChainSelection, KinematicState, PlanarArm, PlanarChain, Pose, SerialChain,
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

/// `PlanarChain`, the planar `(x, y)` task of the URDF chain, is `PlanarArm::fum_scara()`: the
/// same X, J, J̇, K_g and singularity measure `|sin θ₂|`, to 1e-14, and link lengths 0.4, 0.3 m.
#[test]
fn planar_chain_task_equals_planar_arm() {
    let spec = chain_from_urdf_file(
        &repo().join("robots/fum-scara/fum_scara.urdf"),
        &ChainSelection::to_tip("tool"),
    )
    .unwrap();
    let task = PlanarChain::new(Chain::<2>::new(&spec).unwrap()).unwrap();
    let arm = PlanarArm::fum_scara();
    assert!((task.link_lengths()[0] - 0.4).abs() < 1e-15 && (task.link_lengths()[1] - 0.3).abs() < 1e-15);
    let mut worst: f64 = 0.0;
    for (a, b, va, vb, fx, fy) in [
        (0.0, std::f64::consts::FRAC_PI_2, 0.3, -0.2, 3.0, -20.0),
        (-0.7, 2.2, 1.1, 0.4, -7.0, 2.5),
        (2.9, -1.0, -0.9, 0.8, 12.0, 11.0),
    ] {
        let (q, qd, f) = (
            Vector::<2>::new(a, b),
            Vector::<2>::new(va, vb),
            Vector::<2>::new(fx, fy),
        );
        let p = arm.kinematic_state(&q, &qd, &f);
        let c = task.kinematic_state(&q, &qd, &f);
        worst = worst
            .max((p.x - c.x).amax())
            .max((p.j - c.j).amax())
            .max((p.j_dot - c.j_dot).amax())
            .max((p.k_g - c.k_g).amax())
            .max((task.jacobian(&q) - p.j).amax());
        let mut h = [impmap::Matrix::<2, 2>::zeros(); 2];
        task.hessian_into(&q, &mut h);
        let mut hp = [impmap::Matrix::<2, 2>::zeros(); 2];
        arm.hessian_into(&q, &mut hp);
        worst = worst.max((h[0] - hp[0]).amax()).max((h[1] - hp[1]).amax());
        let (mc, mp) = (task.singularity_measure(&c.j), arm.singularity_measure(&p.j));
        assert!(
            (mc - mp).abs() < 1e-14 && (mp - b.sin().abs()).abs() < 1e-14,
            "{mc} vs {mp}"
        );
    }
    assert!(worst <= 1e-14, "PlanarChain and PlanarArm differ by {worst:e}");
}

/// A chain whose axes are not all parallel to the base z axis has no planar task: the UR5
/// (its shoulder turns about a horizontal axis) is refused by name.
#[test]
fn planar_chain_refuses_a_spatial_arm() {
    let err = PlanarChain::new(super::common::ur5()).unwrap_err().to_string();
    assert!(
        err.contains("parallel to the base z axis") && err.contains("shoulder_lift_joint"),
        "{err}"
    );
}
