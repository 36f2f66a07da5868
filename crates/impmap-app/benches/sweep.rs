//! Sweep throughput in model-steps per second (one ode3 step of one joint model or of CIC):
//! a planar sweep (the FUM SCARA over a Cartesian grid, four models, 1 s at h = 1e-4 s per
//! cell) on the summary-only path, on the scalar engine and on the batched engine (portable
//! and AVX2 loops), with 1 and 2 worker threads; the whole `impmap sweep` command, output
//! included; against the single-scenario loop (one `Comparison`, the canonical four models,
//! 2 s) in the same run and, when the environment variable `LIMIT_C` names the compiled C
//! baseline (`limit.c`), that program's canonical run (200,000 steps of four models,
//! `reps=1`, spawned once per iteration). Criterion reports the throughput as elements/s, one
//! element being one model-step.
//!
//! Run with `cargo bench -p impmap-app --bench sweep`; figures are kept in BENCHMARKS.md.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use impmap::force::ForceProfile;
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::batch::Isa;
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Vector};
use impmap_app::sweep::run::Engine;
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
    let mut engines = vec![
        ("scalar", Engine::Scalar),
        ("batched_portable", Engine::Batched(Isa::Portable)),
    ];
    if Isa::Avx2.available() {
        engines.push(("batched_avx2", Engine::Batched(Isa::Avx2)));
    }
    for (name, engine) in engines {
        for threads in [1usize, 2] {
            let pool = run::pool(Some(threads)).expect("a pool");
            let stop = AtomicBool::new(false);
            g.bench_function(format!("{}_cells_{name}_{threads}_threads", cells.len()), |b| {
                b.iter(|| {
                    let r = pool.install(|| run::run_cells_with(&sweep, &cells, &stop, &|_| {}, engine));
                    black_box(r.map(|v| v.len()).unwrap_or(0))
                });
            });
        }
    }
    g.finish();

    // End to end: the command as users run it (default engine, all cores), writing the table,
    // summary, figures and report.
    let dir = std::env::temp_dir().join(format!("impmap-bench-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    let file = dir.join("bench.toml");
    std::fs::write(&file, SWEEP).expect("the bench sweep written");
    let mut g = c.benchmark_group("sweep_end_to_end");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(8))
        .throughput(Throughput::Elements(steps));
    for threads in [1usize, 2] {
        let opts = impmap_app::sweep::Options {
            out: dir.join(format!("out-{threads}")),
            shard: None,
            resume: false,
            discard_partial: false,
            max_cells: None,
            threads: Some(threads),
            quiet: true,
        };
        g.bench_function(format!("command_{}_cells_{threads}_threads", cells.len()), |b| {
            b.iter(|| black_box(impmap_app::sweep::command(&file, false, &opts).expect("the sweep runs")));
        });
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);

    // The C baseline, in the same run, when it is built.
    if let Ok(bin) = std::env::var("LIMIT_C") {
        let mut g = c.benchmark_group("c_baseline");
        g.sample_size(10)
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(6))
            .throughput(Throughput::Elements(200_000 * 4));
        g.bench_function("limit_c_canonical_200k_steps_4_models", |b| {
            b.iter(|| {
                let out = std::process::Command::new(&bin)
                    .arg("reps=1")
                    .output()
                    .expect("the C baseline runs");
                black_box(out.stdout.len())
            });
        });
        g.finish();
    }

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
