//! Six-dimensional tasks: one LDMM right-hand side of the 7-joint Panda with a pose task and
//! its null-space impedance (issue target ≤ 2 µs), and the UR5's four-model pose comparison —
//! CIC on SE(3) (RKMK) beside SMM, CCT and LDMM — over 200,000 ode3 steps.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::law::nullspace::NullSpaceGains;
use impmap::law::JointLaw;
use impmap::mapping::Method;
use impmap::robot::{chain_from_urdf_file, Chain, ChainSelection, SerialChain};
use impmap::sim::pose::{PoseComparison, PoseComparisonConfig};
use impmap::{CartesianGains, Vector};
use std::path::PathBuf;

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
}

fn gains() -> CartesianGains<6> {
    CartesianGains::diagonal(
        [10.0, 10.0, 10.0, 0.2, 0.2, 0.2],
        [150.0, 150.0, 150.0, 3.0, 3.0, 3.0],
        [400.0, 400.0, 400.0, 15.0, 15.0, 15.0],
    )
    .unwrap()
}

fn bench_pose(c: &mut Criterion) {
    let sel = ChainSelection {
        base: None,
        tip: "panda_hand_tcp".into(),
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
    };
    let q0 = Vector::<7>::from_column_slice(&[0.0, -0.52, 0.0, -2.09, 0.0, 1.57, 0.79]);
    let panda = Chain::<7>::new(&chain_from_urdf_file(&repo("robots/panda/panda.urdf"), &sel).unwrap())
        .unwrap()
        .with_reference(&q0)
        .unwrap();
    let ns = NullSpaceGains::scalar(0.2, 4.0, 10.0).unwrap();
    let law = JointLaw::redundant(Method::Ldmm, &panda, gains(), ns, q0).unwrap();
    let q = q0 + Vector::<7>::from_fn(|i, _| 0.05 - 0.02 * i as f64);
    let qd = Vector::<7>::from_element(0.2);
    let w = Vector::<6>::new(3.0, -12.0, 5.0, 0.4, -1.1, 0.7);
    let mut g = c.benchmark_group("joint_law_rhs");
    g.bench_function("panda_pose_nullspace/ldmm", |b| {
        b.iter(|| black_box(law.acceleration(black_box(&q), &qd, &w).unwrap()))
    });
    // The singularity measure inside it: the law asks only whether it is below ten thresholds
    // (the damping band), which the cheap bound answers away from singularities.
    let j = panda.jacobian6(&q);
    g.bench_function("panda_pose_nullspace/singularity_measure_exact", |b| {
        b.iter(|| black_box(SerialChain::<7, 6>::singularity_measure(&panda, black_box(&j))))
    });
    g.bench_function("panda_pose_nullspace/singularity_measure_above_band", |b| {
        b.iter(|| {
            black_box(SerialChain::<7, 6>::singularity_measure_above(
                &panda,
                black_box(&j),
                0.1,
            ))
        })
    });
    g.finish();

    let ur5 = chain_from_urdf_file(&repo("robots/ur5/ur5.urdf"), &ChainSelection::to_tip("tool0")).unwrap();
    let deg = std::f64::consts::PI / 180.0;
    let q0 = Vector::<6>::from_column_slice(&[0.0, -100.0 * deg, 100.0 * deg, -90.0 * deg, -90.0 * deg, 0.0]);
    let ur5 = Chain::<6>::new(&ur5).unwrap().with_reference(&q0).unwrap();
    let force = ForceProfile::new(vec![
        ForceSegment::new(
            PulseShape::Sin2,
            0.0,
            3.0,
            40.0,
            Vector::<6>::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0),
        )
        .unwrap(),
        ForceSegment::new(
            PulseShape::Sin2,
            5.0,
            3.0,
            18f64.sqrt(),
            Vector::<6>::new(0.0, 0.0, 0.0, 1.0, 0.0, 1.0),
        )
        .unwrap(),
    ]);
    let mut g = c.benchmark_group("pose_comparison");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(30));
    g.bench_function("ur5_four_models_200k_ode3", |b| {
        b.iter(|| {
            let cfg = PoseComparisonConfig {
                robot: &ur5,
                gains: gains(),
                equilibrium: q0,
                methods: Method::ALL.to_vec(),
                solver: Solver::Ode3,
                step: 1e-4,
                singularity_threshold: 1e-2,
                windows: vec![(0.0, 3.0), (5.0, 8.0)],
                nullspace: None,
            };
            let mut sim = PoseComparison::new(cfg, force.clone()).unwrap();
            for _ in 0..200_000 {
                sim.step();
            }
            black_box(sim.lanes()[2].stats().max_position_error)
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2));
    targets = bench_pose
}
criterion_main!(benches);
