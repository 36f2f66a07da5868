//! The plant's rigid-body terms against independent formulations: recursive Newton–Euler,
//! kinetic energy from the centre-of-mass velocities, hand-integrated rod inertias, and the
//! Christoffel/passivity identities checked by finite differences.

use impmap::plant::{
    bias_torque, coriolis, forward_dynamics, friction_torque, inverse_dynamics, kinetic_energy, mass_matrix,
    rnea, saturate_torque, JointDrive, LinkInertia, PlantParams,
};
use impmap::{Matrix, Vector};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

fn v(a: f64, b: f64) -> Vector<2> {
    Vector::<2>::new(a, b)
}

/// Random but valid parameters around the FUM SCARA values, including a COM beyond the
/// joint (negative distance, a counterweight) and zero armature.
fn params_strategy() -> impl Strategy<Value = PlantParams> {
    (
        (0.1f64..1.0, 0.1f64..1.0),
        (0.5f64..10.0, -0.1f64..0.5, 0.0f64..0.3),
        (0.5f64..10.0, -0.1f64..0.4, 0.0f64..0.3),
        (0.0f64..0.1, 0.0f64..0.1),
    )
        .prop_map(|((l1, l2), (m1, r1, i1), (m2, r2, i2), (a1, a2))| {
            let drive = |a| JointDrive {
                armature: a,
                viscous: 0.3,
                coulomb: 0.2,
                torque_limit: 30.0,
            };
            PlantParams {
                link_lengths: [l1, l2],
                // Keep every link's inertia about its joint strictly positive.
                links: [
                    LinkInertia {
                        mass: m1,
                        com_distance: r1,
                        inertia: i1 + 1e-3,
                    },
                    LinkInertia {
                        mass: m2,
                        com_distance: r2,
                        inertia: i2 + 1e-3,
                    },
                ],
                joints: [drive(a1), drive(a2)],
                coulomb_smoothing: 0.01,
            }
        })
}

fn angle() -> impl Strategy<Value = f64> {
    -PI..PI
}

/// Positions of the two centres of mass in the base frame [m].
fn com_positions(p: &PlantParams, q: &Vector<2>) -> [[f64; 2]; 2] {
    let (l1, r1, r2) = (
        p.link_lengths[0],
        p.links[0].com_distance,
        p.links[1].com_distance,
    );
    let (p1, p2) = (q[0], q[0] + q[1]);
    [
        [r1 * p1.cos(), r1 * p1.sin()],
        [l1 * p1.cos() + r2 * p2.cos(), l1 * p1.sin() + r2 * p2.sin()],
    ]
}

/// Kinetic energy from the COM velocities (central differences of the COM positions along
/// `qd`), the link spins and the rotors — no mass matrix involved.
fn kinetic_energy_from_velocities(p: &PlantParams, q: &Vector<2>, qd: &Vector<2>) -> f64 {
    let eps = 1e-6;
    let plus = com_positions(p, &(q + qd * eps));
    let minus = com_positions(p, &(q - qd * eps));
    let mut t = 0.0;
    for i in 0..2 {
        let vx = (plus[i][0] - minus[i][0]) / (2.0 * eps);
        let vy = (plus[i][1] - minus[i][1]) / (2.0 * eps);
        t += 0.5 * p.links[i].mass * (vx * vx + vy * vy);
    }
    let w = [qd[0], qd[0] + qd[1]];
    for i in 0..2 {
        t += 0.5 * p.links[i].inertia * w[i] * w[i];
        t += 0.5 * p.joints[i].armature * qd[i] * qd[i];
    }
    t
}

/// `dM/dt` along `qd` by central differences.
fn mass_matrix_rate(p: &PlantParams, q: &Vector<2>, qd: &Vector<2>) -> Matrix<2, 2> {
    let eps = 1e-6;
    (mass_matrix(p, &(q + qd * eps)) - mass_matrix(p, &(q - qd * eps))) / (2.0 * eps)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn mass_matrix_is_symmetric_positive_definite(p in params_strategy(), q1 in angle(), q2 in angle()) {
        prop_assert!(p.validate().is_ok());
        let m = mass_matrix(&p, &v(q1, q2));
        prop_assert_eq!(m[(0, 1)], m[(1, 0)]);
        prop_assert!(m[(0, 0)] > 0.0 && m[(1, 1)] > 0.0);
        let eig = m.symmetric_eigenvalues();
        prop_assert!(eig.min() > 0.0, "eigenvalues {eig:?} at q = ({q1}, {q2})");
        prop_assert!(m.cholesky().is_some());
    }

    #[test]
    fn lagrange_closed_form_matches_newton_euler(
        p in params_strategy(),
        q1 in angle(), q2 in angle(),
        qd1 in -6.0f64..6.0, qd2 in -6.0f64..6.0,
        qdd1 in -30.0f64..30.0, qdd2 in -30.0f64..30.0,
    ) {
        let (q, qd, qdd) = (v(q1, q2), v(qd1, qd2), v(qdd1, qdd2));
        let lagrange = inverse_dynamics(&p, &q, &qd, &qdd);
        let newton_euler = rnea(&p, &q, &qd, &qdd);
        let scale = lagrange.amax().max(1.0);
        prop_assert!(
            (lagrange - newton_euler).amax() <= 1e-12 * scale,
            "Lagrange {lagrange:?} vs RNEA {newton_euler:?}"
        );
    }

    #[test]
    fn newton_euler_splits_into_mass_and_bias(
        p in params_strategy(),
        q1 in angle(), q2 in angle(),
        qd1 in -6.0f64..6.0, qd2 in -6.0f64..6.0,
    ) {
        // RNEA with θ̈ = 0 is the bias C θ̇; RNEA with θ̇ = 0 and θ̈ = eᵢ is column i of M.
        let q = v(q1, q2);
        let qd = v(qd1, qd2);
        let bias = rnea(&p, &q, &qd, &Vector::zeros());
        prop_assert!((bias - bias_torque(&p, &q, &qd)).amax() <= 1e-12 * bias.amax().max(1.0));
        prop_assert!((bias - coriolis(&p, &q, &qd) * qd).amax() <= 1e-12 * bias.amax().max(1.0));
        let m = mass_matrix(&p, &q);
        for i in 0..2 {
            let col = rnea(&p, &q, &Vector::zeros(), &Vector::<2>::ith(i, 1.0));
            prop_assert!((col - m.column(i)).amax() <= 1e-13 * m.amax());
        }
    }

    #[test]
    fn kinetic_energy_matches_com_velocities(
        p in params_strategy(),
        q1 in angle(), q2 in angle(),
        qd1 in -6.0f64..6.0, qd2 in -6.0f64..6.0,
    ) {
        let (q, qd) = (v(q1, q2), v(qd1, qd2));
        let t = kinetic_energy(&p, &q, &qd);
        let t_ref = kinetic_energy_from_velocities(&p, &q, &qd);
        prop_assert!((t - t_ref).abs() <= 1e-8 * t_ref.max(1.0), "{t} vs {t_ref}");
    }

    #[test]
    fn mass_rate_minus_twice_coriolis_is_skew(
        p in params_strategy(),
        q1 in angle(), q2 in angle(),
        qd1 in -6.0f64..6.0, qd2 in -6.0f64..6.0,
    ) {
        let (q, qd) = (v(q1, q2), v(qd1, qd2));
        let m_dot = mass_matrix_rate(&p, &q, &qd);
        let c = coriolis(&p, &q, &qd);
        let n = m_dot - 2.0 * c;
        let tol = 1e-7 * m_dot.amax().max(1.0);
        prop_assert!((n + n.transpose()).amax() <= tol, "Ṁ − 2C = {n:?}");
        // Equivalent Christoffel identity: Ṁ = C + Cᵀ.
        prop_assert!((m_dot - c - c.transpose()).amax() <= tol);
        // And it is not trivially zero when the arm moves and sin θ₂ ≠ 0.
        if q2.sin().abs() > 0.1 && (2.0 * qd1 + qd2).abs() > 0.1 {
            prop_assert!(n[(0, 1)].abs() > 1e-6);
        }
    }

    #[test]
    fn forward_dynamics_inverts_inverse_dynamics_plus_friction(
        p in params_strategy(),
        q1 in angle(), q2 in angle(),
        qd1 in -6.0f64..6.0, qd2 in -6.0f64..6.0,
        qdd1 in -30.0f64..30.0, qdd2 in -30.0f64..30.0,
    ) {
        let (q, qd, qdd) = (v(q1, q2), v(qd1, qd2), v(qdd1, qdd2));
        let tau = rnea(&p, &q, &qd, &qdd) + friction_torque(&p, &qd);
        let back = forward_dynamics(&p, &q, &qd, &tau);
        prop_assert!((back - qdd).amax() <= 1e-9 * qdd.amax().max(1.0), "{back:?} vs {qdd:?}");
    }
}

#[test]
fn fum_scara_mass_matrix_matches_hand_integrated_rods() {
    // Link 1: rod 4 kg + 3 kg at the elbow; link 2: rod 2 kg + 1.5 kg at the tip (module docs).
    // Inertias integrated by hand about each joint axis, armature 0.05 / 0.02 kg·m².
    let p = PlantParams::fum_scara();
    let (l1, l2) = (0.4, 0.3);
    let link1_about_j1 = 4.0 * l1 * l1 / 3.0 + 3.0 * l1 * l1;
    let link2_about_j2 = 2.0 * l2 * l2 / 3.0 + 1.5 * l2 * l2;
    // Link 2 about joint 1 at θ₂ = ±90°: ∫ (l₁² + s²) dm.
    let link2_about_j1_right_angle = 2.0 * (l1 * l1 + l2 * l2 / 3.0) + 1.5 * (l1 * l1 + l2 * l2);
    // The coupling l₁ ∫ s dm of link 2.
    let first_moment = l1 * (2.0 * l2 / 2.0 + 1.5 * l2);

    let m = mass_matrix(&p, &v(0.3, FRAC_PI_2));
    assert!((m[(0, 0)] - (0.05 + link1_about_j1 + link2_about_j1_right_angle)).abs() < 1e-12);
    assert!((m[(0, 1)] - link2_about_j2).abs() < 1e-12);
    assert!((m[(1, 1)] - (0.02 + link2_about_j2)).abs() < 1e-12);

    let m0 = mass_matrix(&p, &v(-1.0, 0.0));
    assert!((m0[(0, 1)] - (link2_about_j2 + first_moment)).abs() < 1e-12);
    assert!(
        (m0[(0, 0)] - (0.05 + link1_about_j1 + link2_about_j1_right_angle + 2.0 * first_moment)).abs()
            < 1e-12
    );
    // The documented equilibrium values.
    assert!((m[(0, 0)] - 1.498).abs() < 1e-3 && (m[(1, 1)] - 0.215).abs() < 1e-3);
}

#[test]
fn rod_with_tip_mass_closed_forms() {
    let rod = LinkInertia::rod_with_tip_mass(0.5, 2.0, 0.0).unwrap();
    assert!((rod.com_distance - 0.25).abs() < 1e-15);
    assert!((rod.inertia - 2.0 * 0.25 / 12.0).abs() < 1e-15);
    let point = LinkInertia::rod_with_tip_mass(0.5, 0.0, 3.0).unwrap();
    assert!((point.com_distance - 0.5).abs() < 1e-15);
    assert!(point.inertia.abs() < 1e-15);
    let both = LinkInertia::rod_with_tip_mass(0.4, 4.0, 3.0).unwrap();
    assert!((both.mass - 7.0).abs() < 1e-15);
    assert!((both.inertia_about_joint() - (4.0 * 0.16 / 3.0 + 3.0 * 0.16)).abs() < 1e-14);
    assert_eq!(PlantParams::fum_scara().links[0], both);
    assert!(PlantParams::fum_scara().validate().is_ok());
}

#[test]
fn friction_is_odd_viscous_plus_smoothed_coulomb() {
    let p = PlantParams::fum_scara();
    let ve = p.coulomb_smoothing;
    let f = friction_torque(&p, &v(ve, -ve));
    assert!((f[0] - (0.4 * ve + 0.5 * 1f64.tanh())).abs() < 1e-15);
    assert!((f[1] + (0.2 * ve + 0.3 * 1f64.tanh())).abs() < 1e-15);
    // Far above v_ε the Coulomb part is flat: the slope is the viscous coefficient.
    let (a, b) = (
        friction_torque(&p, &v(2.0, 2.0)),
        friction_torque(&p, &v(3.0, 3.0)),
    );
    assert!(((b - a)[0] - 0.4).abs() < 1e-12 && ((b - a)[1] - 0.2).abs() < 1e-12);
    assert_eq!(friction_torque(&p, &Vector::zeros()), Vector::<2>::zeros());
    assert_eq!(
        friction_torque(&p.without_friction(), &v(1.0, -2.0)),
        Vector::<2>::zeros()
    );
}

#[test]
fn saturation_clamps_to_the_limits_and_flags() {
    let p = PlantParams::fum_scara(); // limits 40 and 20 N·m
    let (t, s) = saturate_torque(&p, &v(55.0, -19.0));
    assert_eq!((t, s), (v(40.0, -19.0), [true, false]));
    let (t, s) = saturate_torque(&p, &v(-40.0, -20.5));
    assert_eq!((t, s), (v(-40.0, -20.0), [false, true]));
    let (t, s) = saturate_torque(&p.without_torque_limits(), &v(1e6, -1e6));
    assert_eq!((t, s), (v(1e6, -1e6), [false, false]));
}
