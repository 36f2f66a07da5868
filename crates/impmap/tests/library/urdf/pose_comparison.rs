//! The four models side by side on the UR5's 6-D pose task (`sim::pose::PoseComparison`):
//! LDMM stays on CIC (≤ 1e-9 m and rad over every step) while SMM and CCT miss; each force
//! window keeps its own maxima (the moment pulse drives the rotation error); and a model that
//! reaches a singularity stops alone, with the time, while the others run on. A redundant arm
//! (the Panda, borrowed) runs with its null-space gains, and without them is refused.

use super::common::{force_then_moment as force, panda, pose_gains, ur5, ur5_q0 as q0};
use impmap::integrate::Solver;
use impmap::law::nullspace::NullSpaceGains;
use impmap::mapping::Method;
use impmap::robot::Chain;
use impmap::robot::TaskPose;
use impmap::sim::pose::{PoseComparison, PoseComparisonConfig};
use impmap::{Error, Vector};

fn config(threshold: f64) -> PoseComparisonConfig<Chain<6>, 6> {
    PoseComparisonConfig {
        robot: ur5(),
        gains: pose_gains(),
        equilibrium: q0(),
        methods: vec![Method::Smm, Method::Cct, Method::Ldmm],
        solver: Solver::Ode3,
        step: 1e-3,
        singularity_threshold: threshold,
        windows: vec![(0.0, 1.0), (1.0, 2.0)],
        nullspace: None,
    }
}

#[test]
fn ldmm_stays_on_cic_and_the_windows_see_their_own_pulse() {
    let mut sim = PoseComparison::new(config(1e-3), force(1.0)).unwrap();
    sim.run_until(3.0).unwrap();
    assert!(sim.cic_failure().is_none());
    assert!(
        sim.cic_peak_displacement() > 0.05 && sim.cic_peak_rotation() > 0.2,
        "{} {}",
        sim.cic_peak_displacement(),
        sim.cic_peak_rotation()
    );
    let [smm, cct, ldmm] = [0, 1, 2].map(|i| sim.lanes()[i].stats().clone());
    assert!(
        ldmm.max_position_error <= 1e-9 && ldmm.max_rotation_error <= 1e-9,
        "{ldmm:?}"
    );
    for s in [&smm, &cct] {
        assert!(
            s.max_position_error > 1e-3 || s.max_rotation_error > 1e-3,
            "{s:?}"
        );
        assert!(s
            .window_max
            .iter()
            .all(|w| w.0 <= s.max_position_error && w.1 <= s.max_rotation_error));
    }
    // The moment pulse (second window) is where SMM's rotation error peaks.
    assert!(smm.window_max[1].1 > smm.window_max[0].1, "{:?}", smm.window_max);
    assert!(sim.lanes().iter().all(|l| l.failure().is_none()));
}

#[test]
fn a_model_that_reaches_a_singularity_stops_alone() {
    // A threshold between the equilibrium's measure (1) and the lowest measure a model reaches
    // in a free run: that model must stop there; CIC runs on.
    let mut free = PoseComparison::new(config(1e-3), force(1.0)).unwrap();
    free.run_until(3.0).unwrap();
    let lowest = free
        .lanes()
        .iter()
        .map(|l| l.stats().min_singularity_measure)
        .fold(f64::INFINITY, f64::min);
    assert!(lowest < 0.999, "the push must change the measure: {lowest}");
    let threshold = 0.5 * (lowest + 1.0);
    let mut sim = PoseComparison::new(config(threshold), force(1.0)).unwrap();
    sim.run_until(3.0).unwrap();
    let failed: Vec<_> = sim.lanes().iter().filter(|l| l.failure().is_some()).collect();
    assert!(!failed.is_empty(), "some model should reach the band");
    for l in &failed {
        let f = l.failure().unwrap();
        assert!(matches!(f.error, Error::Singular { .. }), "{:?}", f.error);
        assert!(f.time > 0.0 && f.time < 3.0);
        assert!(l.stats().min_singularity_measure <= threshold);
    }
    assert!(sim.cic_failure().is_none());
    assert!((sim.time() - 3.0).abs() < 1e-9);
}

#[test]
fn a_redundant_arm_runs_with_null_space_gains_and_is_refused_without() {
    let q0 = Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]);
    let c = panda().with_reference(&q0).unwrap();
    let cfg = |nullspace| PoseComparisonConfig {
        robot: &c,
        gains: pose_gains(),
        equilibrium: q0,
        methods: vec![Method::Smm, Method::Ldmm],
        solver: Solver::Ode3,
        step: 1e-3,
        singularity_threshold: 1e-3,
        windows: vec![],
        nullspace,
    };
    let e = PoseComparison::new(cfg(None), force(1.0)).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidParameter { field, .. } if field == "nullspace"
        ),
        "{e}"
    );
    let ns = NullSpaceGains::scalar(0.2, 4.0, 10.0).unwrap();
    let mut sim = PoseComparison::new(cfg(Some(ns)), force(1.0)).unwrap();
    sim.run_until(2.5).unwrap();
    let (smm, ldmm) = (sim.lanes()[0].stats(), sim.lanes()[1].stats());
    assert!(
        ldmm.max_position_error <= 1e-9 && ldmm.max_rotation_error <= 1e-9,
        "{ldmm:?}"
    );
    assert!(
        smm.max_position_error > 1e-3 || smm.max_rotation_error > 1e-3,
        "{smm:?}"
    );
    let tip = sim.lane_pose(&sim.lanes()[1]);
    assert!(tip.position_distance(&sim.cic_pose()) <= 1e-9);
}
