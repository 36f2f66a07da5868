//! `Controller::update`, `set_gains` and `tare` allocate nothing: thousands of cycles in every
//! mode, with NaN and out-of-range wrenches, bad cycle times, NaN measurements, saturation,
//! singular holds, unreachable targets and gain changes, counted by a global allocator.

use impmap::control::{ControllerConfig, Input, Limits, Mode, Output, SensorConfig};
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Matrix, Vector};

use crate::common;

use common::counting::allocations;

#[test]
fn update_allocates_nothing_whatever_the_data() {
    let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
    let soft = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
    let stiff = CartesianGains::new(impmap::CartesianImpedance {
        mass: Matrix::<2, 2>::new(30.0, 2.0, 2.0, 20.0),
        damping: Matrix::<2, 2>::new(200.0, 10.0, 10.0, 150.0),
        stiffness: Matrix::<2, 2>::new(250.0, -40.0, -40.0, 180.0),
    })
    .unwrap();
    let (s, c) = 0.2f64.sin_cos();
    let sensor = SensorConfig {
        bias: Some(Vector::<2>::new(0.1, -0.2)),
        rotation: Some(Matrix::<2, 2>::new(c, -s, s, c)),
        cutoff_hz: Some(30.0),
        dead_band: Some(Vector::<2>::new(0.3, 0.3)),
        keep_axes: None,
        max_force: Some(150.0),
        ..SensorConfig::default()
    };
    let modes = [
        Mode::Joint(Method::Smm),
        Mode::Joint(Method::Cct),
        Mode::Joint(Method::Ldmm),
        Mode::Cic,
    ];
    let mut ctrls: Vec<_> = modes
        .iter()
        .map(|&mode| {
            let mut cfg = ControllerConfig::new(PlanarArm::fum_scara(), mode, soft, q0);
            cfg.sensor = sensor;
            cfg.substeps = 2;
            cfg.gain_time_constant = 0.05;
            cfg.limits = Limits {
                max_velocity: Some(Vector::<2>::repeat(1.5)),
                max_acceleration: Some(Vector::<2>::repeat(40.0)),
            };
            cfg.singularity_threshold = if mode == Mode::Cic { 0.0 } else { 0.02 };
            common::planar_controller(cfg).unwrap()
        })
        .collect();
    let mut out = Output::default();
    let mut seen = impmap::control::Status::OK;

    let before = allocations();
    for ctrl in &mut ctrls {
        for k in 0..6000usize {
            let t = k as f64 * 1e-3;
            // Pushes outward hard in the middle of the run (saturation, singular holds,
            // unreachable targets), gently otherwise.
            let push = if (2000..3500).contains(&k) {
                120.0
            } else {
                15.0 * (0.5 + 0.5 * (1.7 * t).sin())
            };
            let mut wrench = Vector::<2>::new(0.8, 0.6) * push;
            let mut dt = 1e-3;
            let mut q_measured = Some(ctrl.command().pos);
            match k % 211 {
                13 => wrench[0] = f64::NAN,
                29 => wrench[1] = f64::NEG_INFINITY,
                47 => wrench = Vector::<2>::new(500.0, 0.0),
                61 => dt = 0.0,
                83 => dt = f64::NAN,
                101 => q_measured = Some(Vector::<2>::new(f64::NAN, 0.0)),
                127 => q_measured = None,
                _ => {}
            }
            if k % 1000 == 500 {
                ctrl.set_gains(if (k / 1000) % 2 == 0 { stiff } else { soft });
            }
            if k == 100 {
                let _ = ctrl.tare();
            }
            let input = Input {
                wrench,
                q_measured,
                dt,
            };
            seen |= ctrl.update(&input, &mut out);
        }
    }
    let after = allocations();
    assert_eq!(after - before, 0, "update allocated {} times", after - before);

    // The run did exercise the bad-data and saturation paths.
    use impmap::control::Status as S;
    for flag in [
        S::HELD_WRENCH_NON_FINITE,
        S::HELD_WRENCH_OVER_LIMIT,
        S::HELD_DT_INVALID,
        S::HELD_Q_MEASURED_NON_FINITE,
        S::VELOCITY_LIMITED,
        S::BLENDING_GAINS,
        S::SINGULARITY_WARNING,
    ] {
        assert!(seen.contains(flag), "flag {flag} never raised ({seen})");
    }
    assert!(seen.intersects(S::HELD_SINGULAR | S::HELD_UNREACHABLE), "{seen}");
    // And the counter does count: a Vec allocates.
    let v: Vec<u8> = Vec::with_capacity(16);
    assert!(allocations() > after && v.capacity() >= 16);
}

/// 3000 cycles of a six-axis controller on the Panda with bad data mixed in and a tare.
fn drive<R, K>(
    ctrl: &mut impmap::control::Controller<R, 7, 6, K>,
    c: &impmap::robot::Chain<7>,
) -> impmap::control::Status
where
    R: impmap::robot::SerialChain<7, 6, Pose = impmap::robot::Pose>,
    K: impmap::control::InverseKinematics<7, 6, impmap::robot::Pose>,
{
    use crate::urdf::controller_pose_task::reading;
    let mut out = ctrl.rest_output();
    let mut seen = impmap::control::Status::OK;
    for k in 0..3000usize {
        let t = k as f64 * 1e-3;
        let push = Vector::<6>::new(
            15.0 * (1.1 * t).sin(),
            -10.0,
            5.0,
            0.3,
            -0.2,
            0.5 * (0.4 * t).cos(),
        );
        let mut wrench = reading(&c.pose(&out.q_cmd), &push);
        let mut dt = 1e-3;
        match k % 307 {
            11 => wrench[2] = f64::NAN,
            23 => wrench[4] = f64::INFINITY,
            37 => wrench[0] = 1e4,
            53 => dt = -1.0,
            71 => dt = 0.4, // a long cycle: CIC's few iterations cannot follow
            _ => {}
        }
        if k == 40 {
            let _ = ctrl.tare();
        }
        seen |= ctrl.update(&Input::new(wrench, dt), &mut out);
    }
    seen
}

/// The six-axis loop on the redundant Panda: SMM, CCT and LDMM with null space and the full
/// sensor pipeline (mount, 1 kg tool, low-pass, dead band, axis selection, range), and CIC mode
/// with damped-least-squares inverse kinematics (including cycles it cannot solve), with bad
/// data mixed in and a tare.
#[test]
fn six_axis_pose_task_update_allocates_nothing() {
    use crate::urdf::common::pose_gains;
    use crate::urdf::controller_pose_task::{mount, nullspace7, panda_chain, panda_q0, tool};
    use impmap::control::ik::DampedLeastSquares;
    use impmap::control::Controller;

    let c = panda_chain();
    let sensor = SensorConfig {
        mount: Some(mount()),
        tool: Some(tool()),
        cutoff_hz: Some(30.0),
        dead_band: Some(Vector::<6>::new(0.2, 0.2, 0.2, 0.01, 0.01, 0.01)),
        keep_axes: Some([true, true, true, false, true, true]),
        max_force: Some(300.0),
        ..SensorConfig::default()
    };
    let mut joint: Vec<Controller<_, 7, 6>> = [Method::Smm, Method::Cct, Method::Ldmm]
        .iter()
        .map(|&m| {
            let mut cfg = ControllerConfig::new(&c, Mode::Joint(m), pose_gains(), panda_q0());
            cfg.nullspace = Some(nullspace7());
            cfg.sensor = sensor;
            cfg.limits = Limits {
                max_velocity: Some(Vector::<7>::repeat(1.0)),
                max_acceleration: Some(Vector::<7>::repeat(30.0)),
            };
            Controller::new(cfg).unwrap()
        })
        .collect();
    let mut cfg = ControllerConfig::new(&c, Mode::Cic, pose_gains(), panda_q0());
    cfg.sensor = sensor;
    cfg.max_dt = 0.5;
    let mut ik = DampedLeastSquares::new(&c);
    ik.max_iterations = 1;
    let mut cic = Controller::with_inverse_kinematics(cfg, ik).unwrap();

    let before = allocations();
    let mut seen = impmap::control::Status::OK;
    for ctrl in &mut joint {
        seen |= drive(ctrl, &c);
    }
    seen |= drive(&mut cic, &c);
    let after = allocations();
    assert_eq!(after - before, 0, "update allocated {} times", after - before);
    use impmap::control::Status as S;
    for flag in [
        S::HELD_WRENCH_NON_FINITE,
        S::HELD_WRENCH_OVER_LIMIT,
        S::HELD_DT_INVALID,
        S::HELD_IK_NOT_CONVERGED,
    ] {
        assert!(seen.contains(flag), "flag {flag} never raised ({seen})");
    }
}
