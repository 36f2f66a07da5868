//! A model driven into a singularity stops alone: its lane of the comparison reports the time
//! and the reason, its state freezes, and CIC and the other joint models run on to the end.

use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Error, Vector};

const END: f64 = 6.0;

/// Table 1 gains at `θ₀ = (0, q2)`, a 4 s sin² pulse of `amp` [N] along `dir`, ode3 at 1 ms.
fn run(q2: f64, amp: f64, dir: Vector<2>) -> Comparison<PlanarArm<2>, ForceProfile<2>, 2, 2> {
    let cfg = ComparisonConfig {
        robot: PlanarArm::fum_scara(),
        gains: CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).unwrap(),
        equilibrium: Vector::<2>::new(0.0, q2),
        methods: Method::ALL.to_vec(),
        solver: Solver::Ode3,
        step: 1e-3,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: vec![(0.0, 4.0)],
    };
    let pulse = ForceSegment::new(PulseShape::Sin2, 0.0, 4.0, amp, dir).unwrap();
    let mut sim = Comparison::new(cfg, ForceProfile::new(vec![pulse])).unwrap();
    sim.run_until(END).unwrap();
    sim
}

fn check_only_failure(sim: &Comparison<PlanarArm<2>, ForceProfile<2>, 2, 2>, failed: Method) {
    assert!(sim.cic_failure().is_none());
    assert!((sim.time() - END).abs() < 1e-9);
    for lane in sim.lanes() {
        let method = lane.method();
        if method == failed {
            let f = lane
                .failure()
                .unwrap_or_else(|| panic!("{method} should have failed"));
            assert!(f.time > 0.5 && f.time < 4.0, "{method} failed at {}", f.time);
            let Error::Singular { measure, threshold } = f.error else {
                panic!("{method}: {:?}", f.error)
            };
            assert!(measure <= threshold && threshold == DEFAULT_SINGULARITY_THRESHOLD);
            // The minimum includes the stage that hit the threshold, so the summary agrees with
            // the failure's reason.
            assert_eq!(lane.stats().min_singularity_measure, measure);
        } else {
            assert!(lane.failure().is_none(), "{method}: {:?}", lane.failure());
        }
    }
    // LDMM keeps following CIC to the end.
    let ldmm = sim.lanes().iter().find(|l| l.method() == Method::Ldmm).unwrap();
    assert!(
        ldmm.stats().max_error_norm < 1e-9,
        "{:e}",
        ldmm.stats().max_error_norm
    );
}

#[test]
fn cct_stops_under_a_pull_near_the_outer_boundary() {
    // A radial pull at θ₂ = 1.2 rad: CCT's geometric stiffness softens it into the singularity.
    let q2: f64 = 1.2;
    let x0 = Vector::<2>::new(0.4 + 0.3 * q2.cos(), 0.3 * q2.sin());
    let sim = run(q2, 10.0, x0);
    check_only_failure(&sim, Method::Cct);
}

#[test]
fn smm_stops_under_a_tangential_push() {
    let q2: f64 = 0.5;
    let x0 = Vector::<2>::new(0.4 + 0.3 * q2.cos(), 0.3 * q2.sin());
    let sim = run(q2, 20.0, Vector::<2>::new(-x0[1], x0[0]));
    check_only_failure(&sim, Method::Smm);
}

#[test]
fn a_failed_lane_is_frozen() {
    let q2: f64 = 1.2;
    let x0 = Vector::<2>::new(0.4 + 0.3 * q2.cos(), 0.3 * q2.sin());
    let mut sim = run(q2, 10.0, x0);
    let frozen = *sim.lanes()[1].state();
    let stats = sim.lanes()[1].stats().clone();
    let live = *sim.lanes()[0].state();
    sim.run_until(END + 1.0).unwrap();
    assert_eq!(*sim.lanes()[1].state(), frozen);
    assert_eq!(*sim.lanes()[1].stats(), stats);
    assert_ne!(*sim.lanes()[0].state(), live);
}
