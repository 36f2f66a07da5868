//! The batched engine's step loop allocates nothing, on every solver and both instruction-set
//! paths, including steps where models fail (a failure carries only plain numbers).

use impmap::force::ForceProfile;
use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::batch::{Batch, BatchCell, BatchConfig, Isa};
use impmap::{CartesianGains, Vector};

use crate::common;

use common::counting::allocations_in;

#[test]
fn batch_run_allocates_nothing() {
    let gains = CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).unwrap();
    let force = ForceProfile::canonical();
    let cell = |q2: f64| BatchCell {
        robot: PlanarArm::fum_scara(),
        gains,
        equilibrium: Vector::<2>::new(0.0, q2),
        force: &force,
    };
    // Near-straight elbows: SMM and CCT run into the singularity under the 20 N pushes.
    let cells = [cell(1.5), cell(0.3), cell(0.2), cell(2.4)];
    for solver in Solver::ALL {
        for isa in [Isa::Portable, Isa::Avx2] {
            let cfg = BatchConfig {
                methods: Method::ALL.to_vec(),
                solver,
                step: 1e-3,
                steps: 6_000,
                singularity_threshold: 1e-2,
                windows: vec![(0.0, 10.0), (10.0, 20.0)],
            };
            let mut b = Batch::new(&cfg, &cells).unwrap();
            let n = allocations_in(|| b.run(isa));
            assert_eq!(n, 0, "{solver} on {}", isa.name());
            assert_eq!(b.steps_done(), 6_000);
            let failed = b
                .outcomes()
                .iter()
                .flat_map(|o| o.models.iter())
                .filter(|m| m.failure.is_some())
                .count();
            assert!(failed > 0, "{solver}: some model must have failed during the run");
        }
    }
}
