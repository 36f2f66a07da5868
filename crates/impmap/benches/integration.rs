//! Integration benchmarks: the canonical scenario's side-by-side integration (CIC + SMM, CCT,
//! LDMM, 200,000 ode3 steps of 0.1 ms, no output), one right-hand-side evaluation of each
//! model, and the one-pass kinematics.
//!
//! Run with `cargo bench -p impmap --bench integration`; figures are kept in BENCHMARKS.md.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use impmap::force::ForceProfile;
use impmap::integrate::{OdeSystem, PhaseState, Solver};
use impmap::law::{CicLaw, JointLaw, DEFAULT_SINGULARITY_THRESHOLD};
use impmap::mapping::Method;
use impmap::robot::{KinematicState, PlanarArm, SerialChain};
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Vector};
use std::time::Duration;

fn gains() -> CartesianGains<2> {
    CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).expect("Table 1 gains are valid")
}

fn q0() -> Vector<2> {
    Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2)
}

fn canonical_config() -> ComparisonConfig<PlanarArm<2>, 2, 2> {
    ComparisonConfig {
        robot: PlanarArm::fum_scara(),
        gains: gains(),
        equilibrium: q0(),
        methods: Method::ALL.to_vec(),
        solver: Solver::Ode3,
        step: 1e-4,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: vec![(0.0, 10.0), (10.0, 20.0)],
    }
}

/// The whole 20 s canonical run: construction is set-up, only `run_until` is timed.
fn canonical_run(c: &mut Criterion) {
    let mut g = c.benchmark_group("canonical");
    g.sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    g.bench_function("four_models_200k_ode3_steps", |b| {
        b.iter_batched(
            || {
                Comparison::new(canonical_config(), ForceProfile::canonical())
                    .expect("canonical scenario is valid")
            },
            |mut sim| {
                sim.run_until(20.0).unwrap();
                black_box(sim.steps_done())
            },
            BatchSize::PerIteration,
        );
    });
    g.finish();
}

/// One right-hand-side evaluation of each model at a state away from equilibrium, during the
/// first force pulse.
fn rhs(c: &mut Criterion) {
    let force = ForceProfile::canonical();
    let t = 1.3;
    let mut g = c.benchmark_group("rhs");
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let cic = CicLaw::new(gains());
    let y = PhaseState::new(Vector::<2>::new(-0.01, -0.05), Vector::<2>::new(0.02, -0.1));
    let sys = cic.driven_by(&force);
    g.bench_function("cic", |b| b.iter(|| sys.derivative(black_box(t), black_box(&y))));
    let y = PhaseState::new(Vector::<2>::new(0.1, 1.8), Vector::<2>::new(0.2, -0.3));
    for method in Method::ALL {
        let law = JointLaw::new(method, PlanarArm::fum_scara(), gains(), q0()).expect("θ₀ is regular");
        let sys = law.driven_by(&force);
        g.bench_function(method.name(), |b| {
            b.iter(|| sys.derivative(black_box(t), black_box(&y)))
        });
    }
    g.finish();
}

/// `X`, `J`, `J̇` and `K_g` in one pass, for the 2R and a 3R planar arm.
fn kinematics(c: &mut Criterion) {
    let mut g = c.benchmark_group("kinematic_state_into");
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let arm2 = PlanarArm::fum_scara();
    let (q, qd, f) = (
        Vector::<2>::new(0.1, 1.8),
        Vector::<2>::new(0.2, -0.3),
        Vector::<2>::new(3.0, -4.0),
    );
    let mut kin = KinematicState::default();
    g.bench_function("planar_2r", |b| {
        b.iter(|| {
            arm2.kinematic_state_into(black_box(&q), black_box(&qd), black_box(&f), &mut kin);
            black_box(&kin);
        })
    });
    let arm3 = PlanarArm::new([0.4, 0.3, 0.2]).expect("positive link lengths");
    let (q, qd) = (Vector::<3>::new(0.1, 1.8, -0.4), Vector::<3>::new(0.2, -0.3, 0.5));
    let mut kin = KinematicState::default();
    g.bench_function("planar_3r", |b| {
        b.iter(|| {
            arm3.kinematic_state_into(black_box(&q), black_box(&qd), black_box(&f), &mut kin);
            black_box(&kin);
        })
    });
    g.finish();
}

criterion_group!(benches, canonical_run, rhs, kinematics);
criterion_main!(benches);
