//! The Rust controller of an experiment file, fed recorded inputs: the reference the C++
//! ros2_control-shaped test compares its commands with, bit for bit.
//!
//! `reference_loop EXPERIMENT.toml METHOD KP KD INPUTS OUTPUTS`
//!
//! The experiment is read by the command-line tool's own reader (`impmap experiment`'s), and
//! its controller built as `impmap experiment` builds it, independently of the C interface's
//! TOML reader. `INPUTS` holds one cycle per line: `dt` and the six raw wrench components, as
//! the 16 hexadecimal digits of their IEEE-754 bits. The measured joints of each cycle are the
//! previous cycle's `q_cmd`, `qd_cmd` (a robot that follows exactly; `θ₀` at rest first).
//! `OUTPUTS` receives one line per cycle: `q_cmd`, `qd_cmd`, `qdd_cmd` and the tracking torque
//! `τ = M(q) θ̈_cmd + C(q, q̇) q̇ + g(q) + K_p (θ_cmd − q) + K_d (θ̇_cmd − q̇)` (RNEA of the
//! chain, clipped at the URDF effort limits), then the core's status bits, all as hex bits.

use impmap::control::{Controller, Input, Mode};
use impmap::mapping::Method;
use impmap::robot::{Chain, Pose, SerialChain, GRAVITY};
use impmap::{with_chain, Vector};
use impmap_app::experiment::chain::config::ChainExperiment;
use impmap_app::experiment::chain::run::controller_config;
use std::fmt::Write as _;
use std::path::Path;

fn hex(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

fn parse_hex(t: &str) -> Result<f64, String> {
    u64::from_str_radix(t, 16)
        .map(f64::from_bits)
        .map_err(|e| format!("`{t}` is not 16 hex digits: {e}"))
}

fn run<const N: usize>(
    c: &Chain<N>,
    exp: &ChainExperiment,
    method: Method,
    kp: f64,
    kd: f64,
    inputs: &str,
) -> Result<String, String>
where
    Chain<N>: SerialChain<N, 6, Pose = Pose>,
{
    let cfg = controller_config::<N, 6, Pose>(exp, c, Mode::Joint(method)).map_err(|e| e.to_string())?;
    let mut ctl = Controller::new(cfg).map_err(|e| e.to_string())?;
    let mut out = ctl.rest_output();
    let (kp, kd) = (Vector::<N>::repeat(kp), Vector::<N>::repeat(kd));
    let mut q = *ctl.equilibrium();
    let mut qd = Vector::<N>::zeros();
    let mut text = String::new();
    for (i, line) in inputs.lines().enumerate() {
        let v: Vec<f64> = line.split_whitespace().map(parse_hex).collect::<Result<_, _>>()?;
        if v.len() != 7 {
            return Err(format!("inputs line {}: {} values, expected 7", i + 1, v.len()));
        }
        let input = Input {
            wrench: Vector::<6>::from_column_slice(&v[1..7]),
            q_measured: Some(q),
            dt: v[0],
        };
        let status = ctl.update(&input, &mut out);
        let mut tau = c.inverse_dynamics(&q, &qd, &out.qdd_cmd, &GRAVITY)
            + kp.component_mul(&(out.q_cmd - q))
            + kd.component_mul(&(out.qd_cmd - qd));
        for (j, t) in tau.iter_mut().enumerate() {
            let lim = c.joint_limits()[j].effort;
            if t.abs() > lim {
                *t = t.clamp(-lim, lim);
            }
        }
        for x in out
            .q_cmd
            .iter()
            .chain(&out.qd_cmd)
            .chain(&out.qdd_cmd)
            .chain(&tau)
        {
            let _ = write!(text, "{} ", hex(*x));
        }
        let _ = writeln!(text, "{:04x}", status.bits());
        q = out.q_cmd;
        qd = out.qd_cmd;
    }
    Ok(text)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 7 {
        eprintln!("usage: reference_loop EXPERIMENT.toml METHOD KP KD INPUTS OUTPUTS");
        std::process::exit(2);
    }
    let result = (|| -> Result<(), String> {
        let exp = ChainExperiment::load(Path::new(&args[1])).map_err(|e| e.to_string())?;
        let method = match args[2].as_str() {
            "smm" => Method::Smm,
            "cct" => Method::Cct,
            "ldmm" => Method::Ldmm,
            other => return Err(format!("unknown method `{other}`")),
        };
        let kp: f64 = args[3].parse().map_err(|e| format!("KP: {e}"))?;
        let kd: f64 = args[4].parse().map_err(|e| format!("KD: {e}"))?;
        let inputs = std::fs::read_to_string(&args[5]).map_err(|e| format!("{}: {e}", args[5]))?;
        let text = with_chain!(&exp.chain, c, N => run::<N>(c, &exp, method, kp, kd, &inputs))?;
        std::fs::write(&args[6], text).map_err(|e| format!("{}: {e}", args[6]))
    })();
    if let Err(e) = result {
        eprintln!("reference_loop: {e}");
        std::process::exit(1);
    }
}
