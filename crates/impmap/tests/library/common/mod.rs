//! Shared set-up of the integration tests: the canonical scenario of spec §5 and scaled
//! variants of its force profile.

#![allow(dead_code)]

pub mod counting;

use impmap::control::{Controller, ControllerConfig};
use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Vector};

/// `θ₀ = (0, 90°)` [rad].
pub fn paper_equilibrium() -> Vector<2> {
    Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2)
}

/// Table 1 gains: `M_x = diag(10, 10)`, `D_x = diag(100, 100)`, `K_x = diag(100, 100)`.
pub fn paper_gains() -> CartesianGains<2> {
    CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).unwrap()
}

/// The canonical configuration: FUM SCARA, Table 1 gains, `θ₀`, ode3 at `h = 1e-4 s`.
pub fn paper_config(methods: Vec<Method>) -> ComparisonConfig<PlanarArm<2>, 2, 2> {
    ComparisonConfig {
        robot: PlanarArm::fum_scara(),
        gains: paper_gains(),
        equilibrium: paper_equilibrium(),
        methods,
        solver: Solver::Ode3,
        step: 1e-4,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: vec![(0.0, 10.0), (10.0, 20.0)],
    }
}

/// The canonical profile with amplitude `a` [N] instead of 20 N: sin² pulses of 5 s along −y
/// at 0 s and along −x at 10 s (spec §5).
pub fn scaled_canonical(a: f64) -> ForceProfile<2> {
    let seg = |t0, u: [f64; 2]| {
        ForceSegment::new(PulseShape::Sin2, t0, 5.0, a, Vector::<2>::new(u[0], u[1])).unwrap()
    };
    ForceProfile::new(vec![seg(0.0, [0.0, -1.0]), seg(10.0, [-1.0, 0.0])])
}

/// Runs the canonical configuration with `methods` under `force` to `t = 20 s`.
pub fn run_paper<F: impmap::force::ForceInput<2>>(
    methods: Vec<Method>,
    force: F,
) -> Comparison<PlanarArm<2>, F, 2, 2> {
    let mut sim = Comparison::new(paper_config(methods), force).unwrap();
    sim.run_until(20.0).unwrap();
    assert_eq!(sim.steps_done(), 200_000);
    sim
}

/// A smooth joint reference around `center` [rad] with exact derivatives: joint `i` moves by
/// `aᵢ sin(2π fᵢ t)` with `a = (0.3, −0.4)` rad and `f = (0.5, 0.7)` Hz.
pub fn sine_reference(center: Vector<2>, t: f64) -> impmap::plant::JointCommand {
    let (a, f) = ([0.3, -0.4], [0.5, 0.7]);
    let mut cmd = impmap::plant::JointCommand::hold(center);
    for i in 0..2 {
        let w = 2.0 * std::f64::consts::PI * f[i];
        cmd.pos[i] += a[i] * (w * t).sin();
        cmd.vel[i] = a[i] * w * (w * t).cos();
        cmd.acc[i] = -a[i] * w * w * (w * t).sin();
    }
    cmd
}

/// A controller of a planar 2R arm in any mode: the arm is its own inverse kinematics, which
/// only [`Mode::Cic`](impmap::control::Mode::Cic) uses.
pub type PlanarController = Controller<PlanarArm<2>, 2, 2, PlanarArm<2>>;

/// Builds a [`PlanarController`] from `cfg`, with `cfg.robot` as the inverse kinematics.
pub fn planar_controller(cfg: ControllerConfig<PlanarArm<2>, 2, 2>) -> impmap::Result<PlanarController> {
    let ik = cfg.robot;
    Controller::with_inverse_kinematics(cfg, ik)
}
