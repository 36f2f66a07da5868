//! The admittance loop on a URDF arm with a six-axis force–torque sensor: the 7-joint Franka
//! Panda, a full pose task (position and orientation), null-space impedance for its extra
//! joint, and the sensor on the hand carrying a 1 kg tool whose weight the controller removes
//! every cycle at the hand's current orientation. The operator pushes along −y and twists about
//! z; the "robot" follows the command perfectly, and a CIC reference on SE(3) fed the same
//! processed wrench shows that LDMM's commands are Cartesian impedance exactly.
//!
//! Run with `cargo run --release -p impmap --example 04_panda_pose_admittance`.

use impmap::control::wrench::{SensorMount, Tool};
use impmap::control::{Controller, ControllerConfig, Input, Mode, SensorConfig};
use impmap::force::ConstantForce;
use impmap::integrate::Solver;
use impmap::law::nullspace::NullSpaceGains;
use impmap::law::se3::CicPoseLaw;
use impmap::mapping::Method;
use impmap::robot::{chain_from_urdf_file, so3, Chain, ChainSelection, TaskPose, GRAVITY};
use impmap::{CartesianGains, Vector};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // --- setup, outside the real-time thread -------------------------------------------
    let urdf = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/panda/panda.urdf");
    let sel = ChainSelection {
        base: None,
        tip: "panda_hand_tcp".into(),
        // The fingers are not part of the arm: hold them closed.
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
    };
    let q0 = Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]);
    // The singularity measure is normalised at the equilibrium (1 there, 0 at a singularity).
    let panda = Chain::<7>::new(&chain_from_urdf_file(&urdf, &sel)?)?.with_reference(&q0)?;
    // [linear; angular] gains: kg and kg·m², N·s/m and N·m·s/rad, N/m and N·m/rad.
    let gains = CartesianGains::diagonal(
        [5.0, 5.0, 5.0, 0.05, 0.05, 0.05],
        [80.0, 80.0, 80.0, 1.5, 1.5, 1.5],
        [300.0, 300.0, 300.0, 10.0, 10.0, 10.0],
    )?;
    let mount = SensorMount {
        rotation: so3::exp(&Vector::<3>::new(0.0, 0.0, -std::f64::consts::FRAC_PI_4)),
        offset: Vector::<3>::new(0.0, 0.0, -0.05),
    };
    let tool = Tool {
        mass: 1.0,
        com: Vector::<3>::new(0.0, 0.01, 0.08),
    };
    let mut cfg = ControllerConfig::new(&panda, Mode::Joint(Method::Ldmm), gains, q0);
    // One joint more than the task has coordinates: M_n, D_n, K_n shape the self-motion.
    cfg.nullspace = Some(NullSpaceGains::scalar(0.2, 4.0, 10.0)?);
    cfg.sensor = SensorConfig {
        mount: Some(mount),
        tool: Some(tool),
        cutoff_hz: Some(30.0),
        dead_band: Some(Vector::<6>::new(0.2, 0.2, 0.2, 0.01, 0.01, 0.01)),
        max_force: Some(150.0),
        ..SensorConfig::default()
    };
    let mut ctrl = Controller::new(cfg)?;
    let x0 = *ctrl.equilibrium_task();
    let twin = CicPoseLaw::new(gains, x0);
    let mut y = twin.rest();

    // --- the loop -----------------------------------------------------------------------
    let mut out = ctrl.rest_output();
    let (mut worst_p, mut worst_r) = (0.0f64, 0.0f64);
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let s = if t < 2.0 {
            (std::f64::consts::PI * t / 2.0).sin().powi(2)
        } else {
            0.0
        };
        let push = Vector::<6>::new(0.0, -20.0 * s, 0.0, 0.0, 0.0, 0.6 * s);
        // What the sensor reads: the push and the tool's weight, in its own axes.
        let hand = panda.pose(&out.q_cmd);
        let com = hand.rotation * (mount.offset + mount.rotation * tool.com);
        let weight = GRAVITY * tool.mass;
        let lever = com.cross(&weight);
        let on_tip = push + Vector::<6>::new(weight[0], weight[1], weight[2], lever[0], lever[1], lever[2]);
        let raw = mount.from_tip_in_base(&on_tip, &hand.rotation);

        let status = ctrl.update(&Input::new(raw, 1e-3), &mut out);
        assert!(!status.is_held(), "{status}");
        // send out.q_cmd (and out.qd_cmd, out.qdd_cmd as feed-forward) to the robot here

        y = Solver::Ode3.step_group(&twin.driven_by(&ConstantForce(out.force)), t, &y, 1e-3)?;
        let (cmd, cic) = (panda.pose(&out.q_cmd), CicPoseLaw::pose(&y));
        worst_p = worst_p.max(cmd.position_distance(&cic));
        worst_r = worst_r.max(cmd.rotation_distance(&cic));
        if k % 500 == 0 {
            let d = cmd.deviation_from(&x0);
            println!(
                "t = {t:.1} s  push {:6.2} N  hand moved ({:+.4}, {:+.4}, {:+.4}) m, turned {:+.4} rad about z",
                -push[1], d[0], d[1], d[2], d[5]
            );
        }
    }
    println!("LDMM against CIC on SE(3): {worst_p:.1e} m, {worst_r:.1e} rad at most");
    Ok(())
}
