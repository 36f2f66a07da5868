//! One robot description and one controller model serve many users: a borrowed (`&R`) or
//! shared (`Arc<R>`) robot gives bit for bit what an owned one gives, in the laws, the
//! comparison and the controller; one `ControllerModel` drives several `ControllerState`s,
//! on several threads, each exactly as its own `Controller` would; a state can be inspected
//! and reset, and making, stepping and resetting one allocates nothing.

use impmap::control::{Controller, ControllerConfig, ControllerModel, Input, Mode, Output, Status};
use impmap::law::JointLaw;
use impmap::mapping::Method;
use impmap::robot::{PlanarArm, SerialChain};
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Vector};
use std::sync::Arc;

use crate::common;
use common::counting::allocations;

fn gains() -> CartesianGains<2> {
    CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap()
}

fn q0() -> Vector<2> {
    common::paper_equilibrium()
}

/// The wrench of cycle `k` of lane `lane`: different pushes for different lanes.
fn wrench(lane: usize, k: usize) -> Vector<2> {
    let t = k as f64 * 1e-3;
    let a = -8.0 - 3.0 * lane as f64;
    Vector::<2>::new(
        0.4 * (3.0 * t).sin(),
        a * (std::f64::consts::PI * t / 2.0).sin().powi(2),
    )
}

/// Runs `n` cycles of lane `lane` on `model` from a fresh state; returns every output.
fn run_lane<R>(model: &ControllerModel<R, 2, 2, PlanarArm<2>>, lane: usize, n: usize) -> Vec<Output<2, 2>>
where
    R: SerialChain<2, 2, Pose = Vector<2>>,
{
    let mut state = model.initial_state();
    let mut out = model.rest_output(&state);
    (0..n)
        .map(|k| {
            model.update(&mut state, &Input::new(wrench(lane, k), 1e-3), &mut out);
            out
        })
        .collect()
}

#[test]
fn borrowed_and_shared_robots_give_what_an_owned_one_gives() {
    let arm = PlanarArm::fum_scara();
    let shared = Arc::new(arm);
    let q = Vector::<2>::new(0.3, 1.2);
    let qd = Vector::<2>::new(-0.4, 0.7);
    let f = Vector::<2>::new(3.0, -12.0);
    for method in Method::ALL {
        let owned = JointLaw::new(method, arm, gains(), q0()).unwrap();
        let borrowed = JointLaw::new(method, &arm, gains(), q0()).unwrap();
        let arc = JointLaw::new(method, Arc::clone(&shared), gains(), q0()).unwrap();
        let a = owned.acceleration(&q, &qd, &f).unwrap();
        assert_eq!(a, borrowed.acceleration(&q, &qd, &f).unwrap());
        assert_eq!(a, arc.acceleration(&q, &qd, &f).unwrap());
    }

    let force = common::scaled_canonical(20.0);
    let owned_cfg = common::paper_config(Method::ALL.to_vec());
    let borrowed_cfg = ComparisonConfig {
        robot: &arm,
        gains: owned_cfg.gains,
        equilibrium: owned_cfg.equilibrium,
        methods: owned_cfg.methods.clone(),
        solver: owned_cfg.solver,
        step: owned_cfg.step,
        singularity_threshold: owned_cfg.singularity_threshold,
        windows: owned_cfg.windows.clone(),
    };
    let mut owned = Comparison::new(owned_cfg, force.clone()).unwrap();
    let mut borrowed = Comparison::new(borrowed_cfg, force).unwrap();
    owned.run_until(0.5).unwrap();
    borrowed.run_until(0.5).unwrap();
    for (a, b) in owned.lanes().iter().zip(borrowed.lanes()) {
        assert_eq!(a.method(), b.method());
        assert_eq!(a.state(), b.state());
        assert_eq!(a.stats(), b.stats());
    }
    assert_eq!(owned.cic_state(), borrowed.cic_state());
}

#[test]
fn one_model_drives_many_states_on_many_threads() {
    let arm = Arc::new(PlanarArm::fum_scara());
    for mode in [Mode::Joint(Method::Ldmm), Mode::Joint(Method::Cct), Mode::Cic] {
        let cfg = ControllerConfig::new(Arc::clone(&arm), mode, gains(), q0());
        let model = ControllerModel::with_inverse_kinematics(cfg, *arm).unwrap();
        // Each lane alone, through its own Controller with an owned robot.
        let alone: Vec<Vec<Output<2, 2>>> = (0..3)
            .map(|lane| {
                let cfg = ControllerConfig::new(PlanarArm::fum_scara(), mode, gains(), q0());
                let mut ctrl = Controller::with_inverse_kinematics(cfg, PlanarArm::fum_scara()).unwrap();
                let mut out = ctrl.rest_output();
                (0..1500)
                    .map(|k| {
                        ctrl.update(&Input::new(wrench(lane, k), 1e-3), &mut out);
                        out
                    })
                    .collect()
            })
            .collect();
        // The same lanes sharing one model, on three threads at once.
        let together: Vec<Vec<Output<2, 2>>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..3)
                .map(|lane| {
                    s.spawn({
                        let model = &model;
                        move || run_lane(model, lane, 1500)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert_eq!(alone, together, "{mode:?}");
        // The lanes really differ (each state is its own).
        assert_ne!(together[0].last(), together[2].last());
        assert!(together.iter().flatten().all(|o| !o.status.is_held()));
    }
}

#[test]
fn a_state_is_inspected_and_reset_without_allocating() {
    let arm = PlanarArm::fum_scara();
    let model = ControllerModel::new(ControllerConfig::new(
        &arm,
        Mode::Joint(Method::Ldmm),
        gains(),
        q0(),
    ))
    .unwrap();
    // Validating gains may allocate; it happens outside the loop.
    let stiffer = CartesianGains::diagonal([25.0; 2], [125.0; 2], [80.0; 2]).unwrap();
    let before = allocations();
    let mut state = model.initial_state();
    let fresh = state.clone();
    let mut out = model.rest_output(&state);
    for k in 0..500 {
        model.update(&mut state, &Input::new(wrench(0, k), 1e-3), &mut out);
    }
    assert!((state.time() - 0.5).abs() < 1e-12);
    assert_eq!(state.command().pos, out.q_cmd);
    assert_eq!(*state.task_command(), out.x_cmd);
    assert_eq!(state.singularity_measure(), out.singularity_measure);
    assert!(state.command().pos != *model.equilibrium());
    model.set_gains(&mut state, stiffer);
    assert!(state.blend().is_blending());
    assert_eq!(*state.blend().target(), stiffer);
    model.reset(&mut state);
    assert_eq!(
        allocations() - before,
        0,
        "initial_state, update, set_gains and reset allocate nothing"
    );
    // Back at rest at the equilibrium with the target gains in effect; the clock at zero.
    assert_eq!(state.command(), fresh.command());
    assert_eq!(state.time(), 0.0);
    assert!(!state.blend().is_blending());
    assert_eq!(*state.blend().current(), stiffer);
    let status = model.update(&mut state, &Input::new(Vector::zeros(), 1e-3), &mut out);
    assert_eq!(status, Status::OK);
    assert_eq!(out.q_cmd, *model.equilibrium());
}
