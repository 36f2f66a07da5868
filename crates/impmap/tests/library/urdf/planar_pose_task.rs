//! The planar pose task `(x, y, φ)` of a 3R arm (`PlanarPoseArm`) against the same arm as a
//! URDF chain: its rows are the chain's x, y and ωz rows, for X, J, J̇ and K_g under a wrench
//! `(Fx, Fy, τz)`; and LDMM reproduces CIC on it.

use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::robot::{
    chain_from_urdf_str, Chain, ChainSelection, KinematicState, PlanarArm, PlanarPoseArm, Pose, SerialChain,
};
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Vector};

const URDF: &str = r#"<robot name="planar3r">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="jt" type="fixed"><parent link="l3"/><child link="tip"/><origin xyz="0.1 0 0"/></joint>
</robot>"#;

#[test]
fn planar_pose_rows_equal_the_chains_x_y_and_wz_rows() {
    let arm = PlanarPoseArm::new(PlanarArm::new([0.4, 0.3, 0.1]).unwrap());
    let chain =
        Chain::<3>::new(&chain_from_urdf_str(URDF, "planar3r.urdf", &ChainSelection::to_tip("tip")).unwrap())
            .unwrap();
    let q = Vector::<3>::new(0.2, 1.4, -0.6);
    let qd = Vector::<3>::new(0.3, -0.7, 1.1);
    let f = Vector::<3>::new(2.0, -5.0, 0.4);
    let a = arm.kinematic_state(&q, &qd, &f);
    let mut b = KinematicState::<3, 6, Pose>::default();
    chain.kinematics_into(
        &q,
        &qd,
        &Vector::<6>::new(f[0], f[1], 0.0, 0.0, 0.0, f[2]),
        &mut b,
    );
    let rows = [0, 1, 5];
    let mut worst: f64 = 0.0;
    for (ra, &rb) in rows.iter().enumerate() {
        for c in 0..3 {
            worst = worst.max((a.j[(ra, c)] - b.j[(rb, c)]).abs());
            worst = worst.max((a.j_dot[(ra, c)] - b.j_dot[(rb, c)]).abs());
        }
    }
    worst = worst.max((a.k_g - b.k_g).amax());
    worst = worst
        .max((a.x[0] - b.x.position[0]).abs())
        .max((a.x[1] - b.x.position[1]).abs());
    let phi = b.x.rotation[(1, 0)].atan2(b.x.rotation[(0, 0)]);
    worst = worst.max((a.x[2] - phi).abs());
    assert!(worst < 1e-14, "{worst:e}");
}

#[test]
fn ldmm_reproduces_cic_on_the_planar_pose_task() {
    let arm = PlanarPoseArm::new(PlanarArm::new([0.4, 0.3, 0.1]).unwrap());
    let gains =
        CartesianGains::diagonal([10.0, 10.0, 0.1], [100.0, 100.0, 1.0], [100.0, 100.0, 2.0]).unwrap();
    let force = ForceProfile::new(vec![ForceSegment::new(
        PulseShape::Sin2,
        0.0,
        1.0,
        15.0,
        Vector::<3>::new(0.6, -0.8, 0.02),
    )
    .unwrap()]);
    let cfg = ComparisonConfig {
        robot: arm,
        gains,
        equilibrium: Vector::<3>::new(0.2, 1.4, -0.6),
        solver: Solver::Ode4,
        step: 1e-3,
        methods: vec![Method::Smm, Method::Ldmm],
        singularity_threshold: 1e-3,
        windows: vec![],
    };
    let mut sim = Comparison::new(cfg, force).unwrap();
    sim.run_until(2.0).unwrap();
    let smm = sim.lanes()[0].stats().max_error_norm;
    let ldmm = sim.lanes()[1].stats().max_error_norm;
    assert!(ldmm < 1e-9, "LDMM {ldmm:e}");
    assert!(smm > 1e-4, "SMM {smm:e}");
}
