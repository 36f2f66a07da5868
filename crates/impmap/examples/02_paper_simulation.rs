//! The paper's simulation (spec §5) on the canonical scenario, CIC and the three joint laws side
//! by side; prints each method's maximum error against CIC.
//!
//! Run with `cargo run --release -p impmap --example 02_paper_simulation`.

use impmap::force::ForceProfile;
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Vector};

fn main() -> Result<(), impmap::Error> {
    let cfg = ComparisonConfig {
        robot: PlanarArm::fum_scara(),
        gains: CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2])?,
        equilibrium: Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2),
        methods: Method::ALL.to_vec(),
        solver: Solver::Ode3,
        step: 1e-4,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: vec![(0.0, 10.0), (10.0, 20.0)],
    };
    let mut sim = Comparison::new(cfg, ForceProfile::canonical())?;
    let start = std::time::Instant::now();
    sim.run_until(20.0)?;
    let elapsed = start.elapsed();
    println!(
        "{} steps in {:.1} ms",
        sim.steps_done(),
        elapsed.as_secs_f64() * 1e3
    );
    println!("peak CIC displacement {:.4} m", sim.cic_peak_displacement());
    for lane in sim.lanes() {
        let s = lane.stats();
        println!(
            "{:>5}: max |e| = {:.3e} m (x {:.3e}, y {:.3e}), failure: {:?}",
            lane.method().label(),
            s.max_error_norm,
            s.max_error_abs[0],
            s.max_error_abs[1],
            lane.failure()
        );
    }
    Ok(())
}
