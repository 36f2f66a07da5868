//! The lane engine's step loop (one scenario's joint models side by side) allocates nothing,
//! on every solver and both instruction-set paths, including steps where models fail.

use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::batch::{BatchCell, BatchConfig, Isa};
use impmap::sim::lanes::LaneComparison;
use impmap::{CartesianGains, Vector};

use crate::common;

use common::counting::allocations_in;

#[test]
fn lane_run_allocates_nothing() {
    let gains = CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).unwrap();
    // 18 N away from the base: CCT loses its equilibrium and stops mid-run.
    let push = ForceSegment::new(PulseShape::Sin2, 0.0, 4.0, 18.0, Vector::<2>::new(0.8, 0.6)).unwrap();
    let force = ForceProfile::new(vec![push]);
    let cell = BatchCell {
        robot: PlanarArm::fum_scara(),
        gains,
        equilibrium: Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2),
        force: &force,
    };
    for solver in Solver::ALL {
        for isa in [Isa::Portable, Isa::Avx2] {
            let cfg = BatchConfig {
                methods: Method::ALL.to_vec(),
                solver,
                step: 1e-3,
                steps: 6_000,
                singularity_threshold: 1e-2,
                windows: vec![(0.0, 2.0), (2.0, 6.0)],
            };
            let mut l = LaneComparison::new(&cfg, cell).unwrap();
            let n = allocations_in(|| l.run(isa));
            assert_eq!(n, 0, "{solver} on {}", isa.name());
            assert_eq!(l.steps_done(), 6_000);
            let o = l.outcome();
            assert!(o.models[2].failure.is_none(), "{solver}: LDMM holds");
            assert!(
                o.models[1].failure.is_some(),
                "{solver}: CCT must have failed during the run"
            );
        }
    }
}
