//! Kinematics of URDF chains (issue targets: the full state — pose, J, J̇ and K_g, exact — in
//! ≤ 1 µs for the 7-joint Panda and ≤ 0.8 µs for the UR5), the Jacobian alone, the default
//! Hessian path for comparison, and parsing + building a chain (outside the hot path).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use impmap::robot::{chain_from_urdf_file, chain_from_urdf_str, Chain, ChainSelection, KinematicState, Pose};
use impmap::{Matrix, Vector};
use std::path::PathBuf;

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
}

fn bench_chain<const N: usize>(c: &mut Criterion, name: &str, chain: &Chain<N>, q: Vector<N>) {
    let qd = Vector::<N>::from_fn(|i, _| 0.3 - 0.1 * i as f64);
    let w = Vector::<6>::new(3.0, -12.0, 5.0, 0.4, -1.1, 0.7);
    let mut kin = KinematicState::<N, 6, Pose>::default();
    let mut g = c.benchmark_group("chain_kinematics");
    g.bench_function(format!("{name}/full_state"), |b| {
        b.iter(|| chain.kinematics_into(black_box(&q), black_box(&qd), black_box(&w), &mut kin))
    });
    g.bench_function(format!("{name}/jacobian"), |b| {
        b.iter(|| black_box(chain.jacobian6(black_box(&q))))
    });
    g.bench_function(format!("{name}/pose"), |b| {
        b.iter(|| black_box(chain.pose(black_box(&q))))
    });
    let mut h = [Matrix::<6, N>::zeros(); N];
    g.bench_function(format!("{name}/hessian"), |b| {
        b.iter(|| chain.hessian6_into(black_box(&q), &mut h))
    });
    g.finish();
}

fn bench_all(c: &mut Criterion) {
    let ur5 = chain_from_urdf_file(&repo("robots/ur5/ur5.urdf"), &ChainSelection::to_tip("tool0")).unwrap();
    let ur5 = Chain::<6>::new(&ur5).unwrap();
    bench_chain(
        c,
        "ur5",
        &ur5,
        Vector::<6>::from_column_slice(&[0.3, -1.2, 1.5, -1.9, -1.5, 0.4]),
    );
    let sel = ChainSelection {
        base: None,
        tip: "panda_hand_tcp".into(),
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
    };
    let panda_path = repo("robots/panda/panda.urdf");
    let panda = Chain::<7>::new(&chain_from_urdf_file(&panda_path, &sel).unwrap()).unwrap();
    bench_chain(
        c,
        "panda",
        &panda,
        Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]),
    );

    // One joint-law right-hand side on a 6-D pose task: kinematics, singularity measure,
    // mapping and the 6×6 solve.
    let law = impmap::law::JointLaw::new(
        impmap::mapping::Method::Ldmm,
        ur5.clone()
            .with_reference(&Vector::<6>::from_column_slice(&[
                0.3, -1.2, 1.5, -1.9, -1.5, 0.4,
            ]))
            .unwrap(),
        impmap::CartesianGains::diagonal(
            [5.0, 5.0, 5.0, 0.05, 0.05, 0.05],
            [80.0, 80.0, 80.0, 1.5, 1.5, 1.5],
            [300.0, 300.0, 300.0, 10.0, 10.0, 10.0],
        )
        .unwrap(),
        Vector::<6>::from_column_slice(&[0.3, -1.2, 1.5, -1.9, -1.5, 0.4]),
    )
    .unwrap();
    let q = Vector::<6>::from_column_slice(&[0.35, -1.1, 1.45, -1.95, -1.4, 0.45]);
    let qd = Vector::<6>::from_element(0.2);
    let w = Vector::<6>::new(3.0, -12.0, 5.0, 0.4, -1.1, 0.7);
    let mut g = c.benchmark_group("joint_law_rhs");
    g.bench_function("ur5_pose/ldmm", |b| {
        b.iter(|| black_box(law.acceleration(black_box(&q), &qd, &w).unwrap()))
    });
    let j = ur5.jacobian6(&q);
    g.bench_function("ur5_pose/singularity_measure", |b| {
        b.iter(|| {
            black_box(impmap::robot::SerialChain::<6, 6>::singularity_measure(
                &ur5,
                black_box(&j),
            ))
        })
    });
    g.finish();

    // Dynamics of the Panda (issue targets: RNEA ≤ 1 µs, CRBA ≤ 1.5 µs).
    let qp = Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]);
    let qdp = Vector::<7>::from_element(0.4);
    let qddp = Vector::<7>::from_element(-0.3);
    let mut g = c.benchmark_group("chain_dynamics");
    g.bench_function("panda/rnea", |b| {
        b.iter(|| black_box(panda.inverse_dynamics(black_box(&qp), &qdp, &qddp, &impmap::robot::GRAVITY)))
    });
    g.bench_function("panda/crba", |b| {
        b.iter(|| black_box(panda.mass_matrix(black_box(&qp))))
    });
    g.bench_function("panda/gravity", |b| {
        b.iter(|| black_box(panda.gravity_torque(black_box(&qp), &impmap::robot::GRAVITY)))
    });
    g.bench_function("panda/forward_dynamics", |b| {
        b.iter(|| {
            black_box(
                panda
                    .forward_dynamics(black_box(&qp), &qdp, &qddp, &impmap::robot::GRAVITY)
                    .unwrap(),
            )
        })
    });
    g.finish();

    let text = std::fs::read_to_string(&panda_path).unwrap();
    let mut g = c.benchmark_group("chain_build");
    g.bench_function("panda/parse_and_build", |b| {
        b.iter(|| {
            Chain::<7>::new(&chain_from_urdf_str(black_box(&text), "panda.urdf", &sel).unwrap()).unwrap()
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2));
    targets = bench_all
}
criterion_main!(benches);
