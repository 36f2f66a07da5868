//! Tool gravity compensation in the controller's six-axis pipeline: with a 1 kg tool on the
//! Panda's hand and no external force, rotating the wrist through many orientations leaves the
//! processed wrench at zero within the sensor noise (while the raw weight swings by ±9.81 N), and
//! an admittance loop at rest under that reading does not drift — at any wrist angle, after a
//! tare taken at another. Without the compensation the same loop sags by millimetres (so the
//! check can fail).

use super::common::pose_gains;
use super::controller_pose_task::{mount, nullspace7, panda_chain, panda_q0, reading, tool};
use impmap::control::{Controller, ControllerConfig, ForcePipeline, Input, Mode, SensorConfig};
use impmap::mapping::Method;
use impmap::robot::TaskPose;
use impmap::Vector;

/// A seeded xorshift generator of zero-mean noise in `[-a, a]`.
struct Noise(u64);
impl Noise {
    fn next(&mut self, a: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        a * (2.0 * ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 1.0)
    }
    fn wrench(&mut self, a: f64) -> Vector<6> {
        Vector::<6>::from_fn(|i, _| self.next(if i < 3 { a } else { a * 0.05 }))
    }
}

const BIAS: [f64; 6] = [1.5, -0.7, 3.2, 0.05, -0.02, 0.08];

#[test]
fn a_rotating_wrist_reads_zero_after_compensation() {
    let c = panda_chain();
    let mut with = ForcePipeline::new(SensorConfig {
        mount: Some(mount()),
        tool: Some(tool()),
        bias: Some(Vector::<6>::from_column_slice(&BIAS)),
        cutoff_hz: Some(20.0),
        ..SensorConfig::default()
    })
    .unwrap();
    let mut without = ForcePipeline::new(SensorConfig {
        mount: Some(mount()),
        bias: Some(Vector::<6>::from_column_slice(&BIAS)),
        cutoff_hz: Some(20.0),
        ..SensorConfig::default()
    })
    .unwrap();
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    let mut q = panda_q0();
    let (mut worst, mut uncompensated) = (0.0f64, 0.0f64);
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for k in 0..20_000 {
        let t = k as f64 * 1e-3;
        q[4] = 1.5 * (0.5 * t).sin();
        q[5] = 1.7 + 1.2 * (0.35 * t).sin();
        q[6] = 0.8 + 2.5 * (0.15 * t).cos();
        let tip = c.pose(&q);
        let raw =
            reading(&tip, &Vector::zeros()) + Vector::<6>::from_column_slice(&BIAS) + noise.wrench(0.05);
        let f = with.process_at(&raw, 1e-3, Some(&tip.rotation)).unwrap();
        let g = without.process_at(&raw, 1e-3, Some(&tip.rotation)).unwrap();
        for i in 0..3 {
            lo[i] = lo[i].min(raw[i]);
            hi[i] = hi[i].max(raw[i]);
        }
        if k > 200 {
            worst = worst.max(f.fixed_rows::<3>(0).norm());
            uncompensated = uncompensated.max(g.fixed_rows::<3>(0).norm());
        }
    }
    let swing = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
    eprintln!("raw swing {swing:.2} N, compensated {worst:.4} N, uncompensated {uncompensated:.2} N");
    assert!(
        swing > 10.0,
        "the weight should swing in the raw reading: {swing} N"
    );
    assert!(worst < 0.05, "compensated force {worst} N with ±0.05 N noise");
    assert!(
        uncompensated > 9.0,
        "without compensation the weight shows: {uncompensated} N"
    );
}

/// Runs an LDMM loop with an ideal plant at rest under the tool's weight (tared once at the
/// first cycle) and returns the largest tip drift \[m\].
fn drift(q0: Vector<7>, compensate: bool) -> f64 {
    let c = panda_chain();
    let mut cfg = ControllerConfig::new(&c, Mode::Joint(Method::Ldmm), pose_gains(), q0);
    cfg.nullspace = Some(nullspace7());
    cfg.sensor = SensorConfig {
        mount: Some(mount()),
        tool: if compensate { Some(tool()) } else { None },
        cutoff_hz: Some(20.0),
        dead_band: Some(Vector::<6>::new(0.01, 0.01, 0.01, 0.0005, 0.0005, 0.0005)),
        ..SensorConfig::default()
    };
    let mut ctrl = Controller::new(cfg).unwrap();
    let x0 = *ctrl.equilibrium_task();
    let mut out = ctrl.rest_output();
    let mut noise = Noise(7);
    // The tare is taken in another wrist pose (the previous tool change), then the arm is here.
    let elsewhere = {
        let mut q = q0;
        q[6] -= 1.3;
        q
    };
    let tare_pose = c.pose(&elsewhere);
    let mut worst = 0.0f64;
    for k in 0..3000 {
        let tip = if k == 0 { tare_pose } else { c.pose(&out.q_cmd) };
        let mut raw = reading(&tip, &Vector::zeros()) + Vector::<6>::from_column_slice(&BIAS);
        if k > 0 {
            raw += noise.wrench(0.05);
        }
        if k == 0 {
            // (An averaged tare: the reading without its noise.)
            // Tare against the reading at the other pose: feed it once through the pipeline.
            let mut p = ForcePipeline::new(*ctrl.sensor().config()).unwrap();
            let _ = p.process_at(&raw, 1e-3, Some(&tare_pose.rotation));
            let bias = p.tare().unwrap();
            let mut cfg = ControllerConfig::new(&c, Mode::Joint(Method::Ldmm), pose_gains(), q0);
            cfg.nullspace = Some(nullspace7());
            cfg.sensor = SensorConfig {
                bias: Some(bias),
                ..*ctrl.sensor().config()
            };
            ctrl = Controller::new(cfg).unwrap();
            out = ctrl.rest_output();
            continue;
        }
        let s = ctrl.update(&Input::new(raw, 1e-3), &mut out);
        assert!(!s.is_held(), "{s}");
        worst = worst.max(c.pose(&out.q_cmd).position_distance(&x0));
    }
    worst
}

#[test]
fn the_arm_does_not_drift_under_its_tools_weight() {
    for wrist in [-2.0, -0.5, 0.8, 2.2] {
        let mut q0 = panda_q0();
        q0[6] = wrist;
        q0[5] = 1.7 + 0.3 * wrist.sin();
        let d = drift(q0, true);
        eprintln!("wrist {wrist}: drift {d:.2e} m");
        assert!(d < 1e-4, "wrist {wrist}: drift {d} m");
    }
    let mut q0 = panda_q0();
    q0[6] = 2.2;
    let d = drift(q0, false);
    eprintln!("without compensation: drift {d:.2e} m");
    assert!(
        d > 1e-3,
        "without compensation the tool's weight should move the arm: {d} m"
    );
}
