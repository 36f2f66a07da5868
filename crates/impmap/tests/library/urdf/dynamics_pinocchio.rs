//! Rigid-body dynamics of URDF chains (RNEA, CRBA, gravity) against Pinocchio's fixtures: M to
//! 1e-12 (symmetrised from Pinocchio's upper triangle by the generator), the non-linear effects
//! and gravity to 1e-11, on the UR5, the Panda (fingers locked, carried by the hand), the xArm 7,
//! the FUM SCARA and the mixed revolute/prismatic chain with a locked side branch; RNEA equals
//! M θ̈ + nle; the closed-form 2R dynamics of `plant` agree with the generic algorithms; and an
//! unactuated, frictionless arm conserves energy to the integrator's order.

use super::common::{fixture, fixture_chain, repo, rows_of, vec_of};
use impmap::integrate::{OdeSystem, PhaseState, Solver};
use impmap::plant as planar;
use impmap::robot::{chain_from_urdf_file, Chain, ChainSelection, GRAVITY};
use impmap::{with_chain, Matrix, Result, Vector};

fn check<const N: usize>(c: &Chain<N>, st: &serde_json::Value, tag: &str) {
    let q = Vector::<N>::from_iterator(vec_of(&st["q"]));
    let qd = Vector::<N>::from_iterator(vec_of(&st["qd"]));
    let m = c.mass_matrix(&q);
    let want = rows_of(&st["M"]);
    let dm = (0..N)
        .flat_map(|i| (0..N).map(move |k| (i, k)))
        .map(|(i, k)| (m[(i, k)] - want[i][k]).abs())
        .fold(0.0, f64::max);
    assert!(dm <= 1e-12, "{tag}: M differs by {dm:e}");
    let nle = c.nonlinear_effects(&q, &qd, &GRAVITY);
    let dn = (0..N)
        .map(|i| (nle[i] - vec_of(&st["nle"])[i]).abs())
        .fold(0.0, f64::max);
    assert!(dn <= 1e-11, "{tag}: nle differs by {dn:e}");
    let g = c.gravity_torque(&q, &GRAVITY);
    let dg = (0..N)
        .map(|i| (g[i] - vec_of(&st["g"])[i]).abs())
        .fold(0.0, f64::max);
    assert!(dg <= 1e-11, "{tag}: g differs by {dg:e}");
    let qdd = Vector::<N>::from_fn(|i, _| 0.5 - 0.2 * i as f64);
    let tau = c.inverse_dynamics(&q, &qd, &qdd, &GRAVITY);
    assert!(
        (tau - (m * qdd + nle)).amax() <= 1e-10 * (1.0 + tau.amax()),
        "{tag}: RNEA ≠ M θ̈ + nle"
    );
}

fn check_robot(name: &str) {
    let fx = fixture(name);
    let chain = fixture_chain(&fx);
    with_chain!(&chain, c, _N => {
        assert!(c.unmodelled_joints().is_empty(), "{name}: {:?}", c.unmodelled_joints());
        for (i, st) in fx["states"].as_array().unwrap().iter().enumerate() {
            check(c, st, &format!("{name} state {i}"));
        }
    });
}

#[test]
fn ur5_dynamics_match_pinocchio() {
    check_robot("ur5");
}

#[test]
fn panda_dynamics_match_pinocchio_with_the_fingers_carried_by_the_hand() {
    check_robot("panda");
}

#[test]
fn xarm7_dynamics_match_pinocchio() {
    check_robot("xarm7");
}

#[test]
fn fum_scara_and_mixed_chain_dynamics_match_pinocchio() {
    check_robot("fum_scara");
    check_robot("good_mixed");
}

#[test]
fn an_unlocked_finger_off_the_chain_is_reported_not_modelled() {
    let spec = chain_from_urdf_file(
        &repo().join("robots/panda/panda.urdf"),
        &ChainSelection::to_tip("panda_hand_tcp"),
    )
    .unwrap();
    assert_eq!(
        spec.unmodelled,
        vec![
            "panda_finger_joint1".to_string(),
            "panda_finger_joint2".to_string()
        ]
    );
}

#[test]
fn the_closed_form_2r_plant_agrees_with_crba_and_rnea() {
    let spec = chain_from_urdf_file(
        &repo().join("robots/fum-scara/fum_scara.urdf"),
        &ChainSelection::to_tip("tool"),
    )
    .unwrap();
    let chain = Chain::<2>::new(&spec).unwrap();
    let params = planar::PlantParams::fum_scara();
    // The URDF carries the links only; the plant adds each motor's reflected rotor inertia.
    let armature = Matrix::<2, 2>::from_diagonal(&Vector::<2>::new(
        params.joints[0].armature,
        params.joints[1].armature,
    ));
    let no_gravity = Vector::<3>::zeros();
    for (q, qd, qdd) in [
        ([0.0, 1.4], [0.3, -0.2], [1.0, 0.5]),
        ([-0.7, 2.2], [1.1, 0.4], [-0.3, 2.0]),
        ([2.9, -1.0], [-0.9, 0.8], [0.0, 0.0]),
    ] {
        let (q, qd, qdd) = (
            Vector::<2>::from(q),
            Vector::<2>::from(qd),
            Vector::<2>::from(qdd),
        );
        let m = chain.mass_matrix(&q) + armature;
        assert!((m - planar::mass_matrix(&params, &q)).amax() < 1e-14);
        let tau = chain.inverse_dynamics(&q, &qd, &qdd, &no_gravity) + armature * qdd;
        assert!((tau - planar::inverse_dynamics(&params, &q, &qd, &qdd)).amax() < 1e-13);
        // Gravity along the vertical joint axes does no work on a SCARA.
        assert!(chain.gravity_torque(&q, &GRAVITY).amax() < 1e-14);
    }
}

/// `θ̈ = M⁻¹(−C θ̇ − g)`: no torque, no friction.
struct Free<'a, const N: usize>(&'a Chain<N>);

impl<const N: usize> OdeSystem for Free<'_, N> {
    type State = PhaseState<N>;
    fn derivative(&self, _t: f64, y: &PhaseState<N>) -> Result<PhaseState<N>> {
        Ok(PhaseState::new(
            y.vel,
            self.0
                .forward_dynamics(&y.pos, &y.vel, &Vector::zeros(), &GRAVITY)?,
        ))
    }
}

#[test]
fn an_unactuated_frictionless_ur5_conserves_energy_to_the_integrators_order() {
    let fx = fixture("ur5");
    let spec = super::common::fixture_spec(&fx);
    let c = Chain::<6>::new(&spec).unwrap();
    let y0 = PhaseState::new(
        Vector::<6>::from_column_slice(&[0.3, -1.2, 1.5, -1.9, -1.5, 0.4]),
        Vector::<6>::from_column_slice(&[0.5, -0.3, 0.2, 0.8, -0.6, 1.0]),
    );
    let energy = |y: &PhaseState<6>| c.kinetic_energy(&y.pos, &y.vel) + c.potential_energy(&y.pos, &GRAVITY);
    let drift = |h: f64| {
        let mut y = y0;
        let n = (1.0 / h).round() as usize;
        for i in 0..n {
            y = Solver::Ode4.step(&Free(&c), i as f64 * h, &y, h).unwrap();
        }
        (energy(&y) - energy(&y0)).abs()
    };
    let (d1, d2) = (drift(1e-3), drift(5e-4));
    let order = (d1 / d2).log2();
    let scale = energy(&y0).abs().max(c.kinetic_energy(&y0.pos, &y0.vel));
    assert!(d1 < 1e-5 * scale, "energy drift {d1:e} J of {scale} J");
    assert!(
        (order - 4.0).abs() < 0.5,
        "energy error order {order:.2} ({d1:e}, {d2:e})"
    );
}
