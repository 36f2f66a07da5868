//! The six-axis loop under abuse: the Panda pose-task controller (LDMM with null space, sensor
//! processing with mount, tool, low-pass, dead band and range check) fed NaN and infinite
//! readings, bursts of 1000 N, beyond the sensor's range, and a jittering cycle time with invalid ones mixed
//! in, for 10⁶ cycles; and CIC mode with damped-least-squares inverse kinematics for 10⁵. No
//! panic, every command finite and bounded, and every injected fault counted as exactly one hold
//! of its kind.

use super::common::pose_gains;
use super::controller_pose_task::{mount, nullspace7, panda_chain, panda_q0, tool};
use impmap::control::ik::DampedLeastSquares;
use impmap::control::{Controller, ControllerConfig, Input, InverseKinematics, Mode, SensorConfig, Status};
use impmap::mapping::Method;
use impmap::robot::{Chain, Pose, SerialChain};
use impmap::Vector;

struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[derive(Default, Debug)]
struct Counts {
    non_finite: u64,
    over_limit: u64,
    bad_dt: u64,
    held_non_finite: u64,
    held_over_limit: u64,
    held_dt: u64,
}

fn abuse<R, K>(ctrl: &mut Controller<R, 7, 6, K>, cycles: u64, seed: u64) -> (Counts, f64, Status)
where
    R: SerialChain<7, 6, Pose = Pose>,
    K: InverseKinematics<7, 6, Pose>,
{
    let q0 = *ctrl.equilibrium();
    let mut rng = Rng(seed);
    let mut out = ctrl.rest_output();
    let mut n = Counts::default();
    let mut worst = 0.0f64;
    let mut seen = Status::OK;
    let mut burst = 0u32;
    for k in 0..cycles {
        let t = k as f64 * 1e-3;
        // A bounded operator push, turning, with the tool's weight roughly on top.
        let s = (0.7 * t).sin();
        let mut w = Vector::<6>::new(
            15.0 * s,
            -10.0 * (0.3 * t).cos(),
            8.0 * s - 9.81,
            0.5 * s,
            -0.3,
            0.4 * s,
        );
        let mut dt = 1e-3 * (0.5 + rng.unit());
        let r = rng.unit();
        let mut over = false;
        if burst > 0 {
            burst -= 1;
            w[0] += 1000.0;
            over = true;
        } else if r < 0.0005 {
            burst = 20;
        }
        let mut fault_dt = false;
        let mut fault_nf = false;
        if r > 0.999 {
            dt = [0.0, -1e-3, f64::NAN, f64::INFINITY, 1.0][(rng.unit() * 5.0) as usize % 5];
            fault_dt = true;
        } else if r > 0.99 {
            w[(rng.unit() * 6.0) as usize % 6] = if rng.unit() < 0.5 {
                f64::NAN
            } else {
                f64::NEG_INFINITY
            };
            fault_nf = true;
        }
        let status = ctrl.update(&Input::new(w, dt), &mut out);
        seen |= status;
        // The dt check comes first; then the reading is validated, then its range.
        if fault_dt {
            n.bad_dt += 1;
        } else if fault_nf {
            n.non_finite += 1;
        } else if over {
            n.over_limit += 1;
        }
        n.held_dt += u64::from(status.contains(Status::HELD_DT_INVALID));
        n.held_non_finite += u64::from(status.contains(Status::HELD_WRENCH_NON_FINITE));
        n.held_over_limit += u64::from(status.contains(Status::HELD_WRENCH_OVER_LIMIT));
        assert!(
            out.q_cmd
                .iter()
                .chain(out.qd_cmd.iter())
                .chain(out.qdd_cmd.iter())
                .all(|v| v.is_finite()),
            "cycle {k}: non-finite command"
        );
        worst = worst.max((out.q_cmd - q0).amax());
    }
    (n, worst, seen)
}

fn sensor() -> SensorConfig<6> {
    SensorConfig {
        mount: Some(mount()),
        tool: Some(tool()),
        cutoff_hz: Some(30.0),
        dead_band: Some(Vector::<6>::new(0.2, 0.2, 0.2, 0.01, 0.01, 0.01)),
        max_force: Some(200.0),
        ..SensorConfig::default()
    }
}

fn check(n: &Counts, worst: f64) {
    assert!(n.bad_dt > 0 && n.non_finite > 0 && n.over_limit > 0, "{n:?}");
    assert_eq!(n.held_dt, n.bad_dt, "{n:?}");
    assert_eq!(n.held_non_finite, n.non_finite, "{n:?}");
    assert_eq!(n.held_over_limit, n.over_limit, "{n:?}");
    // The push is bounded, so is the command: within 0.5 rad of the equilibrium.
    assert!(worst < 0.5, "command wandered {worst} rad");
}

#[test]
fn a_million_abusive_cycles_on_the_panda() {
    let c: Chain<7> = panda_chain();
    let mut cfg = ControllerConfig::new(&c, Mode::Joint(Method::Ldmm), pose_gains(), panda_q0());
    cfg.nullspace = Some(nullspace7());
    cfg.sensor = sensor();
    let mut ctrl = Controller::new(cfg).unwrap();
    let (n, worst, seen) = abuse(&mut ctrl, 1_000_000, 0x2545_f491_4f6c_dd1d);
    eprintln!("LDMM: {n:?}, worst |q − q0| = {worst:.3} rad, flags {seen}");
    check(&n, worst);
}

#[test]
fn cic_mode_with_inverse_kinematics_survives_the_same() {
    let c: Chain<7> = panda_chain();
    let mut cfg = ControllerConfig::new(&c, Mode::Cic, pose_gains(), panda_q0());
    cfg.sensor = sensor();
    let mut ctrl = Controller::with_inverse_kinematics(cfg, DampedLeastSquares::new(&c)).unwrap();
    let (n, worst, seen) = abuse(&mut ctrl, 100_000, 99);
    eprintln!("CIC: {n:?}, worst |q − q0| = {worst:.3} rad, flags {seen}");
    check(&n, worst);
}
