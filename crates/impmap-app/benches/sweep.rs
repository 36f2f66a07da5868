//! Sweep throughput in model-steps per second (one ode3 step of one joint model or of CIC):
//! a 32-cell planar sweep (the FUM SCARA over a Cartesian grid, four models, 1 s at
//! h = 1e-4 s per cell) on the summary-only path with 1 and 2 worker threads, against the
//! single-scenario loop (one `Comparison`, the canonical four models, 2 s) in the same run.
//! Criterion reports the throughput as elements/s, one element being one model-step.
//!
//! Run with `cargo bench -p impmap-app --bench sweep`; figures are kept in BENCHMARKS.md.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use impmap::force::ForceProfile;
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Vector};
use impmap_app::sweep::{run, spec::Sweep};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

const SWEEP: &str = r#"name = "bench"
[robot]
kind = "fum-scara"
[equilibrium]
unit = "deg"
joints = [0.0, 90.0]
[gains]
mass = [10.0, 10.0]
damping = [100.0, 100.0]
stiffness = [100.0, 100.0]
[force]
[[force.segments]]
shape = "sin2"
start = 0.0
duration = 1.0
amplitude = 5.0
direction = [0.0, -1.0]
[simulation]
solver = "ode3"
step = 1e-4
end_time = 1.0
methods = ["smm", "cct", "ldmm"]
[sweep]
pose = "cartesian"
x = [-0.5, 0.5, 4]
y = [0.2, 0.5, 4]
directions = [0.0, 90.0]
"#;

fn sweep_throughput(c: &mut Criterion) {
    let sweep = Sweep::parse(SWEEP, "bench.toml", None).expect("the bench sweep is valid");
    let (cells, _) = sweep.cells();
    let steps: u64 = cells.iter().map(|c| run::model_steps(&sweep, c)).sum();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(6))
        .throughput(Throughput::Elements(steps));
    for threads in [1usize, 2] {
        let pool = run::pool(Some(threads)).expect("a pool");
        let stop = AtomicBool::new(false);
        g.bench_function(format!("{}_cells_{threads}_threads", cells.len()), |b| {
            b.iter(|| {
                let r = pool.install(|| run::run_cells(&sweep, &cells, &stop, &|_| {}));
                black_box(r.map(|v| v.len()).unwrap_or(0))
            });
        });
    }
    g.finish();

    // The single-scenario loop: one comparison of the canonical four models, 2 s.
    let cfg = || ComparisonConfig {
        robot: PlanarArm::fum_scara(),
        gains: CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).expect("Table 1 gains"),
        equilibrium: Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2),
        methods: Method::ALL.to_vec(),
        solver: Solver::Ode3,
        step: 1e-4,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: vec![(0.0, 10.0), (10.0, 20.0)],
    };
    let mut g = c.benchmark_group("single_scenario");
    g.sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .throughput(Throughput::Elements(20_000 * 4));
    g.bench_function("four_models_20k_ode3_steps", |b| {
        b.iter_batched(
            || Comparison::new(cfg(), ForceProfile::canonical()).expect("valid"),
            |mut sim| {
                sim.run_until(2.0).unwrap();
                black_box(sim.steps_done())
            },
            BatchSize::PerIteration,
        );
    });
    g.finish();
}

criterion_group!(benches, sweep_throughput);
criterion_main!(benches);
