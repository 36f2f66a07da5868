//! The canonical scenario (spec §5: the FUM SCARA at `θ₀ = (0, 90°)`, the paper's Table 1
//! gains, two 20 N sin² pulses, CIC + SMM + CCT + LDMM, ode3, h = 1e-4 s, 20 s = 200,000
//! steps), summary only, in one run on three engines: the scalar loop (one `Comparison`), the
//! lane engine (`impmap::sim::lanes`, the three joint models side by side in one register;
//! AVX2 and portable loops; beside it, for scale, the cell-batched engine given this one
//! cell) and, when the environment variable `LIMIT_C` names the compiled C
//! baseline (`limit.c`), that program's canonical run (`reps=1`, spawned once per iteration,
//! as the sweep benchmark does). Criterion reports the throughput as elements/s, one element
//! being one model-step (one ode3 step of one joint model or of CIC): 800,000 per run.
//!
//! Run with `LIMIT_C=... cargo bench -p impmap-app --bench canonical`; figures are kept in
//! BENCHMARKS.md.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use impmap::force::ForceProfile;
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::batch::{Batch, BatchCell, BatchConfig, Isa};
use impmap::sim::lanes::LaneComparison;
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Vector};
use std::time::Duration;

const STEPS: u64 = 200_000;

fn canonical(c: &mut Criterion) {
    let gains = CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).expect("Table 1 gains");
    let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
    let force = ForceProfile::canonical();
    let windows = vec![(0.0, 5.0), (10.0, 15.0)];
    let mut g = c.benchmark_group("canonical_200k_steps_4_models");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(6))
        .throughput(Throughput::Elements(STEPS * 4));

    g.bench_function("scalar_loop", |b| {
        b.iter_batched(
            || {
                let cfg = ComparisonConfig {
                    robot: PlanarArm::fum_scara(),
                    gains,
                    equilibrium: q0,
                    methods: Method::ALL.to_vec(),
                    solver: Solver::Ode3,
                    step: 1e-4,
                    singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
                    windows: windows.clone(),
                };
                Comparison::new(cfg, force.clone()).expect("valid")
            },
            |mut sim| {
                for _ in 0..STEPS {
                    sim.step();
                }
                black_box(sim.lanes()[2].stats().max_error_norm)
            },
            BatchSize::PerIteration,
        );
    });

    let cfg = BatchConfig {
        methods: Method::ALL.to_vec(),
        solver: Solver::Ode3,
        step: 1e-4,
        steps: STEPS,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: windows.clone(),
    };
    let cell = BatchCell {
        robot: PlanarArm::fum_scara(),
        gains,
        equilibrium: q0,
        force: &force,
    };
    for isa in [Isa::Portable, Isa::Avx2] {
        if !isa.available() {
            continue;
        }
        // For scale: the cell-batched engine with this one cell (one pass per joint model).
        g.bench_function(format!("batch_of_one_cell_{}", isa.name()), |b| {
            b.iter_batched(
                || Batch::new(&cfg, &[cell]).expect("valid"),
                |mut one| {
                    one.run(isa);
                    black_box(one.steps_done())
                },
                BatchSize::PerIteration,
            );
        });
        g.bench_function(format!("lanes_{}", isa.name()), |b| {
            b.iter_batched(
                || LaneComparison::new(&cfg, cell).expect("valid"),
                |mut l| {
                    l.run(isa);
                    black_box(l.steps_done())
                },
                BatchSize::PerIteration,
            );
        });
    }

    if let Ok(bin) = std::env::var("LIMIT_C") {
        g.bench_function("limit_c", |b| {
            b.iter(|| {
                let out = std::process::Command::new(&bin)
                    .arg("reps=1")
                    .output()
                    .expect("the C baseline runs");
                black_box(out.stdout.len())
            });
        });
    }
    g.finish();
}

criterion_group!(benches, canonical);
criterion_main!(benches);
