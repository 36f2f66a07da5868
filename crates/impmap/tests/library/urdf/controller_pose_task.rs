//! The admittance controller on URDF arms with a 6-D pose task: with an ideal plant (the arm is
//! where it is commanded), LDMM's joint commands put the tip where the Cartesian reference — CIC
//! on SE(3), integrated on the group with the same solver and fed the same processed wrench each
//! cycle (the run's own twin) — puts it, to ≤ 1e-9 m and rad, on the UR5 (square) and the Panda
//! (redundant, with null-space impedance), sensor processing (mount, 1 kg tool, low-pass)
//! included. CIC mode with damped-least-squares inverse kinematics follows the same twin; SMM
//! does not (so the check can fail). Without null-space gains the Panda's joint modes are
//! refused by name.

use super::common::{panda, pose_gains, ur5, ur5_q0};
use impmap::control::ik::DampedLeastSquares;
use impmap::control::wrench::{SensorMount, Tool};
use impmap::control::{Controller, ControllerConfig, Input, Mode, Output, SensorConfig, Status};
use impmap::force::ConstantForce;
use impmap::integrate::Solver;
use impmap::law::nullspace::NullSpaceGains;
use impmap::law::se3::CicPoseLaw;
use impmap::mapping::Method;
use impmap::robot::{so3, Chain, Pose, SerialChain, TaskPose, GRAVITY};
use impmap::{Error, Vector};

pub fn panda_q0() -> Vector<7> {
    Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8])
}

pub fn panda_chain() -> Chain<7> {
    panda().with_reference(&panda_q0()).unwrap()
}

pub fn nullspace7() -> NullSpaceGains<7> {
    NullSpaceGains::scalar(0.2, 4.0, 10.0).unwrap()
}

pub fn mount() -> SensorMount {
    SensorMount {
        rotation: so3::exp(&Vector::<3>::new(0.0, 0.0, -std::f64::consts::FRAC_PI_4)),
        offset: Vector::<3>::new(0.0, 0.0, -0.05),
    }
}

pub fn tool() -> Tool {
    Tool {
        mass: 1.0,
        com: Vector::<3>::new(0.0, 0.01, 0.08),
    }
}

/// Mount, 1 kg tool and a 40 Hz low-pass.
pub fn sensor6() -> SensorConfig<6> {
    SensorConfig {
        mount: Some(mount()),
        tool: Some(tool()),
        cutoff_hz: Some(40.0),
        ..SensorConfig::default()
    }
}

/// The operator's wrench at time `t` \[s\], at the tip origin in base axes: a push that turns
/// in 3-D and a twist.
pub fn operator(t: f64) -> Vector<6> {
    let s = (std::f64::consts::PI * t / 1.5).sin().powi(2) * f64::from(u8::from(t < 1.5));
    Vector::<6>::new(
        20.0 * s * (1.3 * t).cos(),
        -15.0 * s,
        10.0 * s * (0.7 * t).sin(),
        0.8 * s,
        -0.5 * s,
        1.2 * s * (2.0 * t).cos(),
    )
}

/// The reading of a sensor on `mount` carrying `tool` when the operator exerts `push` on the
/// tip at pose `tip`: the tool's weight built from where its centre of mass is in space.
pub fn reading(tip: &Pose, push: &Vector<6>) -> Vector<6> {
    let (m, tool) = (mount(), tool());
    let com_base = tip.rotation * (m.offset + m.rotation * tool.com);
    let weight = GRAVITY * tool.mass;
    let m_tip = com_base.cross(&weight);
    let w_tool = Vector::<6>::new(weight[0], weight[1], weight[2], m_tip[0], m_tip[1], m_tip[2]);
    m.from_tip_in_base(&(w_tool + push), &tip.rotation)
}

/// Runs `ctrl` for 3 s at 1 kHz with an ideal plant and its own CIC twin; returns the largest
/// position [m] and rotation [rad] differences, CIC's peak displacement and the statuses seen.
fn against_twin<R, K, const N: usize>(
    ctrl: &mut Controller<R, N, 6, K>,
    chain: &Chain<N>,
) -> (f64, f64, f64, Status)
where
    R: SerialChain<N, 6, Pose = Pose>,
    K: impmap::control::InverseKinematics<N, 6, Pose>,
{
    let gains = *ctrl.target_gains();
    let x0 = *ctrl.equilibrium_task();
    let twin = CicPoseLaw::new(gains, x0);
    let mut y = twin.rest();
    let mut out: Output<N, 6, Pose> = ctrl.rest_output();
    let (mut ep, mut er, mut peak) = (0.0f64, 0.0f64, 0.0f64);
    let mut seen = Status::OK;
    let dt = 1e-3;
    for k in 0..3000 {
        let t = k as f64 * dt;
        let tip = chain.pose(&out.q_cmd);
        let status = ctrl.update(&Input::new(reading(&tip, &operator(t)), dt), &mut out);
        seen |= status;
        assert!(!status.is_held(), "cycle {k}: {status}");
        // The twin is driven by the same processed wrench over the same cycle.
        let w = ConstantForce(out.force);
        y = Solver::Ode3.step_group(&twin.driven_by(&w), t, &y, dt).unwrap();
        let (p, r) = (chain.pose(&out.q_cmd), CicPoseLaw::pose(&y));
        ep = ep.max(p.position_distance(&r));
        er = er.max(p.rotation_distance(&r));
        peak = peak.max(r.deviation_from(&x0).norm());
    }
    eprintln!("against the twin: {ep:.2e} m, {er:.2e} rad (CIC peak deviation {peak:.3})");
    (ep, er, peak, seen)
}

#[test]
fn ldmm_commands_match_the_twin_on_the_ur5() {
    let c = ur5();
    let mut cfg = ControllerConfig::new(&c, Mode::Joint(Method::Ldmm), pose_gains(), ur5_q0());
    cfg.sensor = sensor6();
    let mut ctrl = Controller::new(cfg).unwrap();
    let (ep, er, peak, _) = against_twin(&mut ctrl, &c);
    assert!(peak > 0.03, "the push moved the tip {peak}");
    assert!(
        ep <= 1e-9 && er <= 1e-9,
        "UR5 LDMM vs its twin: {ep:e} m, {er:e} rad"
    );
}

#[test]
fn ldmm_commands_match_the_twin_on_the_redundant_panda() {
    let c = panda_chain();
    let mut cfg = ControllerConfig::new(&c, Mode::Joint(Method::Ldmm), pose_gains(), panda_q0());
    cfg.sensor = sensor6();
    cfg.nullspace = Some(nullspace7());
    let mut ctrl = Controller::new(cfg).unwrap();
    let (ep, er, peak, _) = against_twin(&mut ctrl, &c);
    assert!(peak > 0.03, "the push moved the tip {peak}");
    assert!(
        ep <= 1e-9 && er <= 1e-9,
        "Panda LDMM vs its twin: {ep:e} m, {er:e} rad"
    );
}

#[test]
fn smm_commands_leave_the_twin() {
    let c = panda_chain();
    let mut cfg = ControllerConfig::new(&c, Mode::Joint(Method::Smm), pose_gains(), panda_q0());
    cfg.sensor = sensor6();
    cfg.nullspace = Some(nullspace7());
    let mut ctrl = Controller::new(cfg).unwrap();
    let (ep, _, _, _) = against_twin(&mut ctrl, &c);
    assert!(
        ep > 1e-4,
        "SMM should differ from CIC at large displacement: {ep:e} m"
    );
}

#[test]
fn cic_mode_with_damped_least_squares_follows_the_twin() {
    for redundant in [false, true] {
        let (ep, er, peak) = if redundant {
            let c = panda_chain();
            let mut cfg = ControllerConfig::new(&c, Mode::Cic, pose_gains(), panda_q0());
            cfg.sensor = sensor6();
            let mut ctrl = Controller::with_inverse_kinematics(cfg, DampedLeastSquares::new(&c)).unwrap();
            let (ep, er, peak, _) = against_twin(&mut ctrl, &c);
            (ep, er, peak)
        } else {
            let c = ur5();
            let mut cfg = ControllerConfig::new(&c, Mode::Cic, pose_gains(), ur5_q0());
            cfg.sensor = sensor6();
            let mut ctrl = Controller::with_inverse_kinematics(cfg, DampedLeastSquares::new(&c)).unwrap();
            let (ep, er, peak, _) = against_twin(&mut ctrl, &c);
            (ep, er, peak)
        };
        assert!(peak > 0.03, "{peak}");
        // The inverse kinematics converges to 1e-12 each cycle.
        assert!(
            ep <= 1e-9 && er <= 1e-9,
            "CIC mode (redundant: {redundant}): {ep:e} m, {er:e} rad"
        );
    }
}

#[test]
fn a_target_the_solver_cannot_reach_is_a_counted_hold_not_a_jump() {
    let c = ur5();
    let mut cfg = ControllerConfig::new(&c, Mode::Cic, pose_gains(), ur5_q0());
    cfg.max_dt = 1.0;
    let mut ik = DampedLeastSquares::new(&c);
    ik.max_iterations = 1;
    let mut ctrl = Controller::with_inverse_kinematics(cfg, ik).unwrap();
    let mut out = ctrl.rest_output();
    let mut held = 0;
    for _ in 0..50 {
        let before = out.q_cmd;
        // A hard push over long cycles: one Gauss–Newton step cannot reach 1e-12.
        let s = ctrl.update(
            &Input::new(Vector::<6>::new(300.0, -200.0, 100.0, 5.0, 3.0, -4.0), 0.2),
            &mut out,
        );
        if s.contains(Status::HELD_IK_NOT_CONVERGED) {
            held += 1;
            assert_eq!(out.q_cmd, before, "a non-converged cycle must hold the command");
            assert!(out.qd_cmd.amax() == 0.0);
        }
        assert!(out.q_cmd.iter().all(|v| v.is_finite()));
    }
    assert!(held > 0, "no cycle reported non-convergence");
}

#[test]
fn the_panda_needs_nullspace_gains_in_joint_modes() {
    let c = panda_chain();
    for m in [Method::Smm, Method::Cct, Method::Ldmm] {
        let cfg = ControllerConfig::new(&c, Mode::Joint(m), pose_gains(), panda_q0());
        assert!(matches!(
            Controller::new(cfg),
            Err(Error::InvalidParameter { field, .. }) if field == "nullspace"
        ));
    }
}

#[test]
fn a_mount_or_tool_without_a_pose_task_is_refused() {
    let bad = SensorConfig::<3> {
        tool: Some(tool()),
        ..SensorConfig::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(Error::InvalidParameter { field, .. }) if field == "tool"
    ));
    let both = SensorConfig::<6> {
        mount: Some(mount()),
        rotation: Some(impmap::Matrix::<6, 6>::identity()),
        ..SensorConfig::default()
    };
    assert!(matches!(
        both.validate(),
        Err(Error::InvalidParameter { field, .. }) if field == "rotation"
    ));
}
