//! The paper's experiment (spec §5), in software on the Panda: an operator pushes the hand along
//! one base axis through a six-axis sensor (mount, 1 kg tool, bias, seeded noise), only that
//! axis is selected, and each method runs separately — the admittance controller sends its
//! joint commands to a simulated arm (`ChainPlant`: rigid-body dynamics from the URDF, computed-
//! torque position control at 1 kHz over a 10 kHz plant) whose measured pose the sensor sees —
//! and each run is compared with its own CIC twin (CIC on SE(3) fed that run's processed
//! wrench). LDMM's command follows its twin to ≤ 1e-9 and stays on the pushing axis; SMM and
//! CCT leave both by millimetres; the arm tracks the command to within its position controller's
//! lag.

use super::common::pose_gains;
use super::controller_pose_task::{mount, nullspace7, panda_chain, panda_q0, reading, tool};
use impmap::control::{Controller, ControllerConfig, Input, Mode, SensorConfig};
use impmap::force::ConstantForce;
use impmap::integrate::Solver;
use impmap::law::se3::CicPoseLaw;
use impmap::mapping::Method;
use impmap::plant::{ChainCommand, ChainPlant, ChainPlantConfig};
use impmap::robot::TaskPose;
use impmap::Vector;

struct Noise(u64);
impl Noise {
    fn wrench(&mut self, a: f64) -> Vector<6> {
        Vector::<6>::from_fn(|i, _| {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            let u = 2.0 * ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 1.0;
            u * if i < 3 { a } else { 0.05 * a }
        })
    }
}

/// One run's figures.
#[derive(Debug)]
struct Run {
    /// `max |p_cmd − p_twin|` \[m\] and `max |log(R_cmd R_twinᵀ)|` \[rad\].
    vs_twin: (f64, f64),
    /// Largest off-axis displacement of the command's tip (x and z) \[m\].
    off_axis: f64,
    /// Largest displacement along the pushing axis (−y) \[m\].
    along: f64,
    /// Largest |p_arm − p_cmd| \[m\].
    tracking: f64,
}

fn run(method: Method) -> Run {
    let c = panda_chain();
    let q0 = panda_q0();
    let bias = Vector::<6>::new(0.8, -1.1, 2.4, 0.03, 0.02, -0.04);
    let mut cfg = ControllerConfig::new(&c, Mode::Joint(method), pose_gains(), q0);
    cfg.nullspace = Some(nullspace7());
    cfg.sensor = SensorConfig {
        mount: Some(mount()),
        tool: Some(tool()),
        bias: Some(bias),
        cutoff_hz: Some(20.0),
        dead_band: Some(Vector::<6>::new(0.2, 0.2, 0.2, 0.01, 0.01, 0.01)),
        max_force: Some(150.0),
        ..SensorConfig::default()
    }
    .with_only_axis(1);
    let mut ctrl = Controller::new(cfg).unwrap();
    let mut plant = ChainPlant::new(&c, ChainPlantConfig::ideal_drives(), q0).unwrap();
    let x0 = *ctrl.equilibrium_task();
    let twin = CicPoseLaw::new(pose_gains(), x0);
    let mut y = twin.rest();
    let mut out = ctrl.rest_output();
    let mut noise = Noise(0x1234_5678);
    let dt = 1e-3;
    let mut r = Run {
        vs_twin: (0.0, 0.0),
        off_axis: 0.0,
        along: 0.0,
        tracking: 0.0,
    };
    for k in 0..5000 {
        let t = k as f64 * dt;
        // The operator's hand: 25 N along −y, sin² over 3 s, with a 3 N sideways wobble and a
        // small twist that axis selection must drop.
        let s = if t < 3.0 {
            (std::f64::consts::PI * t / 3.0).sin().powi(2)
        } else {
            0.0
        };
        let push = Vector::<6>::new(
            3.0 * s * (4.0 * t).sin(),
            -25.0 * s,
            2.0 * s,
            0.2 * s,
            0.0,
            -0.3 * s,
        );
        // The sensor sits on the real (simulated) arm, not on the command.
        let arm = c.pose(&plant.state().pos);
        let raw = reading(&arm, &push) + bias + noise.wrench(0.05);
        let status = ctrl.update(&Input::new(raw, dt), &mut out);
        assert!(!status.is_held(), "{method:?} cycle {k}: {status}");
        y = Solver::Ode3
            .step_group(&twin.driven_by(&ConstantForce(out.force)), t, &y, dt)
            .unwrap();
        plant
            .step(&ChainCommand {
                pos: out.q_cmd,
                vel: out.qd_cmd,
                acc: out.qdd_cmd,
            })
            .unwrap();
        let (cmd, tw) = (c.pose(&out.q_cmd), CicPoseLaw::pose(&y));
        r.vs_twin.0 = r.vs_twin.0.max(cmd.position_distance(&tw));
        r.vs_twin.1 = r.vs_twin.1.max(cmd.rotation_distance(&tw));
        let d = cmd.position - x0.position;
        r.off_axis = r.off_axis.max(d[0].abs()).max(d[2].abs());
        r.along = r.along.max(-d[1]);
        r.tracking = r.tracking.max(c.pose(&plant.state().pos).position_distance(&cmd));
    }
    eprintln!("{method:?}: {r:?}");
    r
}

#[test]
fn ldmm_stays_on_the_pushing_axis_and_on_its_twin() {
    let ldmm = run(Method::Ldmm);
    assert!(ldmm.along > 0.04, "the push should move the hand: {}", ldmm.along);
    assert!(
        ldmm.vs_twin.0 <= 1e-9 && ldmm.vs_twin.1 <= 1e-9,
        "LDMM vs its twin: {:?}",
        ldmm.vs_twin
    );
    // Only y is selected: CIC moves along y alone, and so does LDMM.
    assert!(ldmm.off_axis <= 1e-9, "LDMM off the axis by {} m", ldmm.off_axis);
    assert!(
        ldmm.tracking < 0.01,
        "the arm lags the command by {} m",
        ldmm.tracking
    );
    for m in [Method::Smm, Method::Cct] {
        let r = run(m);
        assert!(r.vs_twin.0 > 1e-4, "{m:?} should leave its twin: {:?}", r.vs_twin);
        assert!(r.off_axis > 1e-4, "{m:?} should leave the axis: {}", r.off_axis);
    }
}
