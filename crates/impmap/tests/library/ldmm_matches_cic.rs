//! LDMM reproduces Cartesian impedance exactly (spec §3): on the canonical scenario the
//! end-effector of the LDMM joint law stays on the CIC trajectory to integration roundoff,
//! while SMM and CCT visibly leave it.

use crate::common;

use impmap::force::ForceProfile;
use impmap::mapping::Method;
use impmap::robot::SerialChain;

#[test]
fn ldmm_matches_cic_on_the_canonical_scenario() {
    let sim = common::run_paper(Method::ALL.to_vec(), ForceProfile::canonical());
    assert!(sim.cic_failure().is_none());
    // The scenario is a large displacement: 20 N on 100 N/m moves CIC by ~0.16 m.
    assert!(
        sim.cic_peak_displacement() > 0.1,
        "peak {}",
        sim.cic_peak_displacement()
    );

    for lane in sim.lanes() {
        assert!(
            lane.failure().is_none(),
            "{}: {:?}",
            lane.method(),
            lane.failure()
        );
    }
    let ldmm = sim.lanes().iter().find(|l| l.method() == Method::Ldmm).unwrap();
    let s = ldmm.stats();
    assert!(
        s.max_error_norm < 1e-10,
        "max |X_LDMM − X_CIC| = {:e} m",
        s.max_error_norm
    );
    assert!(s.max_error_abs.amax() <= s.max_error_norm);
    for (window, (n, _)) in s.window_max.iter().enumerate() {
        assert!(*n <= s.max_error_norm, "window {window}");
    }
    // The final positions agree too, recomputed from the lane's own joint state.
    let x_ldmm = sim.robot().forward_kinematics(&ldmm.state().pos);
    assert!((x_ldmm - sim.cic_position()).norm() < 1e-10);

    // The small-displacement methods do not match: the comparison is able to see an error.
    for lane in sim.lanes().iter().filter(|l| l.method() != Method::Ldmm) {
        assert!(
            lane.stats().max_error_norm > 1e-3,
            "{}: {:e}",
            lane.method(),
            lane.stats().max_error_norm
        );
    }
}
