//! The 6-D and 3-D singularity measure (spec §8): σ_min of the Jacobian with its linear rows
//! scaled by 1/L, normalised at the reference pose. It is 1 there, 0 at a known singularity
//! (the UR5 with its wrist aligned), and does not change when every length is rescaled.

use super::common::repo;
use impmap::robot::{
    chain_from_urdf_file, chain_from_urdf_str, sigma_min, sigma_min_above, Chain, ChainSelection, SerialChain,
};
use impmap::{Matrix, Vector};

fn ur5() -> Chain<6> {
    let spec = chain_from_urdf_file(
        &repo().join("robots/ur5/ur5.urdf"),
        &ChainSelection::to_tip("tool0"),
    )
    .unwrap();
    Chain::<6>::new(&spec).unwrap()
}

fn q0() -> Vector<6> {
    Vector::<6>::from_column_slice(&[0.3, -1.2, 1.5, -1.9, -1.5, 0.4])
}

#[test]
fn one_at_the_reference_and_zero_with_the_wrist_aligned() {
    let c = ur5().with_reference(&q0()).unwrap();
    let m6 = SerialChain::<6, 6>::singularity_measure(&c, &c.jacobian6(&q0()));
    assert!((m6 - 1.0).abs() < 1e-12, "{m6}");
    let j3 = SerialChain::<6, 3>::jacobian(&c, &q0());
    let m3 = SerialChain::<6, 3>::singularity_measure(&c, &j3);
    assert!((m3 - 1.0).abs() < 1e-12, "{m3}");
    // Wrist 2 at 0 aligns the axes of wrist 1 and wrist 3: a wrist singularity.
    let mut q = q0();
    q[4] = 0.0;
    let m = SerialChain::<6, 6>::singularity_measure(&c, &c.jacobian6(&q));
    assert!(m < 1e-12, "wrist-aligned measure {m:e}");
    // And it grows continuously away from it.
    q[4] = 1e-3;
    let m_near = SerialChain::<6, 6>::singularity_measure(&c, &c.jacobian6(&q));
    assert!(m_near > 1e-5 && m_near < 1e-2, "{m_near:e}");
}

#[test]
fn invariant_to_the_unit_of_length() {
    // The same 3-joint arm in metres and in millimetres.
    let arm = |s: f64| {
        format!(
            "<robot name=\"a\"><link name=\"b\"/><link name=\"l1\"/><link name=\"l2\"/><link name=\"l3\"/><link name=\"t\"/>\
             <joint name=\"j1\" type=\"revolute\"><parent link=\"b\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/><limit effort=\"1\" velocity=\"1\" lower=\"-3\" upper=\"3\"/></joint>\
             <joint name=\"j2\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l2\"/><origin xyz=\"0 0 {a}\"/><axis xyz=\"0 1 0\"/><limit effort=\"1\" velocity=\"1\" lower=\"-3\" upper=\"3\"/></joint>\
             <joint name=\"j3\" type=\"revolute\"><parent link=\"l2\"/><child link=\"l3\"/><origin xyz=\"{b} 0 0\"/><axis xyz=\"0 1 0\"/><limit effort=\"1\" velocity=\"1\" lower=\"-3\" upper=\"3\"/></joint>\
             <joint name=\"jt\" type=\"fixed\"><parent link=\"l3\"/><child link=\"t\"/><origin xyz=\"{c} 0 0\"/></joint></robot>",
            a = 0.3 * s,
            b = 0.4 * s,
            c = 0.25 * s
        )
    };
    let q = Vector::<3>::new(0.2, -0.4, 1.1);
    let qr = Vector::<3>::new(0.0, -0.6, 0.9);
    let mut measures = Vec::new();
    for s in [1.0, 1000.0] {
        let spec = chain_from_urdf_str(&arm(s), "a.urdf", &ChainSelection::to_tip("t")).unwrap();
        let c = Chain::<3>::new(&spec).unwrap().with_reference(&qr).unwrap();
        let j = SerialChain::<3, 3>::jacobian(&c, &q);
        measures.push(SerialChain::<3, 3>::singularity_measure(&c, &j));
        let j6 = c.jacobian6(&q);
        measures.push(SerialChain::<3, 6>::singularity_measure(&c, &j6));
    }
    assert!((measures[0] - measures[2]).abs() < 1e-12, "{measures:?}");
    assert!((measures[1] - measures[3]).abs() < 1e-12, "{measures:?}");
    assert!(
        measures[0] > 0.01 && (measures[0] - 1.0).abs() > 1e-3,
        "{measures:?}"
    );
}

#[test]
fn sigma_min_matches_a_known_matrix() {
    // diag(3, 2, 0.5) rotated: singular values 3, 2, 0.5.
    let r = impmap::robot::so3::exp(&Vector::<3>::new(0.3, -0.8, 0.5));
    let s = impmap::robot::so3::exp(&Vector::<3>::new(-1.1, 0.2, 0.7));
    let a: Matrix<3, 3> = r * Matrix::<3, 3>::from_diagonal(&Vector::<3>::new(3.0, 2.0, 0.5)) * s;
    assert!((sigma_min(&a) - 0.5).abs() < 1e-14);
    // A 6×4 with orthonormal columns scaled: σ_min is the smallest scale.
    let mut b = Matrix::<6, 4>::zeros();
    for (i, v) in [1.5, 0.25, 4.0, 0.9].iter().enumerate() {
        b[(i, i)] = *v;
    }
    assert!((sigma_min(&b) - 0.25).abs() < 1e-15);
    assert!((sigma_min(&b.transpose()) - 0.25).abs() < 1e-15);
}

/// The cheap bound the joint laws use: exact at or below the floor, and above it a value
/// between `σ_min / √K` and `σ_min` (K = 6 for a 6×7 Jacobian); the chain's
/// `singularity_measure_above` is the exact measure near the wrist singularity.
#[test]
fn the_bound_is_exact_below_the_floor_and_a_lower_bound_above() {
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for case in 0..200 {
        let mut a = Matrix::<6, 7>::from_fn(|_, _| next());
        if case % 4 == 0 {
            // Nearly rank-deficient: one row close to a combination of two others.
            let r = a.row(1) * 0.7 + a.row(2) * 0.3;
            a.set_row(4, &(r + Matrix::<1, 7>::from_fn(|_, _| 1e-4 * next())));
        }
        let exact = sigma_min(&a);
        for floor in [0.0, 0.05, 0.2, 10.0] {
            let b = sigma_min_above(&a, floor);
            if b <= floor {
                assert_eq!(b, exact, "case {case}, floor {floor}");
            } else {
                // The exact value itself is good to about 1e-8 σ_max near a singularity.
                let tol = 1e-8 * a.norm();
                assert!(
                    b <= exact + tol && b >= exact / 6f64.sqrt() - tol,
                    "case {case}: {b} vs {exact}"
                );
            }
        }
        assert_eq!(sigma_min_above(&a, f64::INFINITY), exact);
    }
    let c = ur5().with_reference(&q0()).unwrap();
    let mut q = q0();
    q[4] = 1e-3; // wrist nearly aligned
    let j = c.jacobian6(&q);
    let exact = SerialChain::<6, 6>::singularity_measure(&c, &j);
    assert!(exact < 0.05, "{exact}");
    assert_eq!(SerialChain::<6, 6>::singularity_measure_above(&c, &j, 0.1), exact);
    let far = SerialChain::<6, 6>::singularity_measure_above(&c, &c.jacobian6(&q0()), 0.1);
    assert!(far > 0.1 && far <= 1.0 + 1e-12, "{far}");
}

#[test]
fn the_measure_hands_on_the_cholesky_factor_of_j_jt() {
    // The factor the measure computes for the scaled Jacobian, rescaled, is that of J Jᵀ
    // itself, and the projector built from it is the projector.
    use impmap::law::nullspace::{projector, projector_from_factor};
    let panda = super::controller_pose_task::panda_chain();
    for k in 0..20 {
        let q = Vector::<7>::from_fn(|i, _| {
            0.3 * ((k * 7 + i * 3) as f64).sin() + [0.0, -0.4, 0.0, -2.0, 0.0, 1.7, 0.8][i]
        });
        let j6 = panda.jacobian6(&q);
        for floor in [0.0, 0.1, 10.0] {
            let (m, l) = SerialChain::<7, 6>::singularity_measure_above_with_gram(&panda, &j6, floor);
            assert_eq!(
                m,
                SerialChain::<7, 6>::singularity_measure_above(&panda, &j6, floor)
            );
            let l = l.expect("a 6×7 Jacobian of full rank has a factor");
            let g = j6 * j6.transpose();
            let err = (l * l.transpose() - g).amax() / g.amax();
            assert!(err < 1e-13, "pose {k}: L Lᵀ misses J Jᵀ by {err:e}");
            let p = projector_from_factor(&j6, &l).unwrap();
            assert!((p - projector(&j6, 0.0).unwrap()).amax() < 1e-12);
            assert!((j6 * p).amax() < 1e-12, "J P = {:e}", (j6 * p).amax());
        }
        let j3 = SerialChain::<7, 3>::jacobian(&panda, &q);
        let (_, l3) = SerialChain::<7, 3>::singularity_measure_above_with_gram(&panda, &j3, 0.1);
        let l3 = l3.unwrap();
        let g3 = j3 * j3.transpose();
        assert!((l3 * l3.transpose() - g3).amax() / g3.amax() < 1e-13);
    }
    // A tall Jacobian (more task rows than joints) has no factor of J Jᵀ to hand on.
    let c = ur5();
    let j = c.jacobian6(&q0());
    let five = Matrix::<6, 5>::from_fn(|r, col| j[(r, col)]);
    assert!(impmap::robot::sigma_min_above_with_factor(&five, 0.0).1.is_none());
}

fn shipped<const N: usize>(urdf: &str, tip: &str, lock: &[&str]) -> Chain<N> {
    let sel = ChainSelection {
        base: None,
        tip: tip.into(),
        lock: lock.iter().map(|j| (j.to_string(), 0.0)).collect(),
    };
    Chain::<N>::new(&chain_from_urdf_file(&repo().join(urdf), &sel).unwrap()).unwrap()
}

/// σ_min / σ_max of the scaled 6-row Jacobian by an SVD, independent of the chain's own method.
fn svd_ratio<const N: usize>(c: &Chain<N>, q: &Vector<N>) -> f64 {
    let mut j = c.jacobian6(q);
    for r in 0..3 {
        for col in 0..N {
            j[(r, col)] /= c.length_scale();
        }
    }
    let s = nalgebra::DMatrix::from_column_slice(6, N, j.as_slice()).singular_values();
    s.min() / s.max()
}

#[test]
fn the_default_reference_is_not_singular_for_the_panda_the_xarm_and_the_ur5() {
    // θ = 0 is the stretched, singular arm for all three: the measure used to be normalised
    // by round-off there (about 1e-9), so it read 1e7 at ordinary poses.
    let panda = shipped::<7>(
        "robots/panda/panda.urdf",
        "panda_hand",
        &["panda_finger_joint1", "panda_finger_joint2"],
    );
    let xarm = shipped::<7>("robots/xarm7/xarm7.urdf", "link_eef", &[]);
    let ur5 = shipped::<6>("robots/ur5/ur5.urdf", "tool0", &[]);
    assert!(svd_ratio(&panda, &Vector::zeros()) < 1e-6);
    assert!(svd_ratio(&xarm, &Vector::zeros()) < 1e-6);
    assert!(svd_ratio(&ur5, &Vector::zeros()) < 1e-6);
    // The Panda's and the xArm's limits are not centred on 0: the middle of the limits, with
    // the elbow bent, is their reference.
    let mid = |c: &Chain<7>| {
        Vector::<7>::from_fn(|i, _| {
            let l = c.joint_limits()[i];
            0.5 * (l.lower + l.upper)
        })
    };
    assert_eq!(panda.reference(), &mid(&panda));
    assert_eq!(xarm.reference(), &mid(&xarm));
    // The UR5's are (±2π): the middle is θ = 0 again, so the reference is the middle plus
    // 0.5 rad on every revolute joint, clamped to the limits.
    for (i, v) in ur5.reference().iter().enumerate() {
        let l = ur5.joint_limits()[i];
        assert_eq!(
            *v,
            (0.5 * (l.lower + l.upper) + 0.5).clamp(l.lower, l.upper),
            "ur5 joint {i}"
        );
    }
    assert!(svd_ratio(&panda, panda.reference()) > 1e-3);
    assert!(svd_ratio(&xarm, xarm.reference()) > 1e-3);
    assert!(svd_ratio(&ur5, ur5.reference()) > 1e-3);
    // 1 at the reference, of order 1 at an ordinary pose, 0 at θ = 0.
    let q = Vector::<7>::from_column_slice(&[0.1, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7]);
    for c in [&panda, &xarm] {
        let at = |q: &Vector<7>| SerialChain::<7, 6>::singularity_measure(c, &c.jacobian6(q));
        assert!((at(c.reference()) - 1.0).abs() < 1e-12);
        let m = at(&q);
        assert!(m > 0.05 && m < 20.0, "{m}");
        assert!(at(&Vector::zeros()) < 1e-5, "{}", at(&Vector::zeros()));
        assert_eq!(c.singularity_normalised(), [true, true]);
    }
}

#[test]
fn a_reference_is_singular_relative_to_the_largest_singular_value() {
    // At θ = 0 σ_min of the Panda's scaled Jacobian is round-off (1e-9 to 1e-8 σ_max), which
    // passed the old absolute 1e-12.
    let panda = shipped::<7>(
        "robots/panda/panda.urdf",
        "panda_hand",
        &["panda_finger_joint1", "panda_finger_joint2"],
    );
    match panda.clone().with_reference(&Vector::zeros()) {
        Err(impmap::Error::Singular { measure, threshold }) => {
            assert!(
                measure < threshold && threshold == impmap::robot::SINGULAR_RATIO,
                "{measure:e} {threshold:e}"
            );
        }
        other => panic!("{other:?}"),
    }
    // A position task whose Jacobian has a zero column at every pose: the third joint turns
    // about an axis through the tip, so J_v (3×3) has rank 2 everywhere (its third column is
    // round-off, which passed the old absolute 1e-12).
    let text = "<robot name=\"a\"><link name=\"b\"/><link name=\"l1\"/><link name=\"l2\"/><link name=\"l3\"/><link name=\"t\"/>\
        <joint name=\"j1\" type=\"revolute\"><parent link=\"b\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/></joint>\
        <joint name=\"j2\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l2\"/><origin xyz=\"0 0 0.3\"/><axis xyz=\"0 1 0\"/></joint>\
        <joint name=\"j3\" type=\"revolute\"><parent link=\"l2\"/><child link=\"l3\"/><origin xyz=\"0.4 0 0\" rpy=\"0.3 0.2 0.1\"/><axis xyz=\"1 0 0\"/></joint>\
        <joint name=\"jt\" type=\"fixed\"><parent link=\"l3\"/><child link=\"t\"/><origin xyz=\"0.1 0 0\"/></joint></robot>";
    let c =
        Chain::<3>::new(&chain_from_urdf_str(text, "a.urdf", &ChainSelection::to_tip("t")).unwrap()).unwrap();
    for q in [[0.2, -0.4, 1.1], [1.0, 0.7, -0.3]] {
        let q = Vector::<3>::from_column_slice(&q);
        let j3 = SerialChain::<3, 3>::jacobian(&c, &q);
        assert!(j3.column(2).amax() < 1e-15);
        assert!(
            matches!(c.clone().with_reference(&q), Err(impmap::Error::Singular { .. })),
            "{q:?}"
        );
    }
    // No pose normalises its position measure, so it stays σ_min itself.
    assert!(!c.singularity_normalised()[1]);
}
