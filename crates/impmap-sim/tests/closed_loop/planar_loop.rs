//! The planar closed loop: stepping it equals running it, its step allocates nothing, LDMM's
//! command follows the CIC twin on an ideal plant where SMM's does not, a recorded log drives
//! it as the operator would, and bad configurations name their field.

use crate::counting::allocations_in;
use impmap::control::{ControllerConfig, Limits, Mode, SensorConfig};
use impmap::force::SampledForce;
use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::plant::{PlantParams, PositionController, PositionControllerConfig, PositionGains, PositionLaw};
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Error, Vector};
use impmap_sim::operator::{ForceSensor, Hand, HandParams, SensorParams};
use impmap_sim::planar::{ForceSource, PlanarLoop, PlanarLoopConfig, PlanarPlant};

const PERIOD: f64 = 1e-3;

fn hand() -> HandParams {
    HandParams {
        direction: Vector::<2>::new(0.0, -1.0),
        stiffness: 300.0,
        damping: 15.0,
        lateral_stiffness: 40.0,
        lateral_damping: 4.0,
        start: 0.2,
        reach_time: 1.0,
        reach: 0.2,
        hold_time: 1.0,
        release_time: 0.5,
        retract: 0.05,
    }
}

fn sensor(noise: f64) -> SensorParams {
    SensorParams {
        bias: Vector::<2>::new(0.35, -0.6),
        noise_std: Vector::<2>::repeat(noise),
        seed: 2017,
    }
}

/// The paper experiment's controller (Table 2 gains, θ₀ = (0, 90°)) in `mode`.
fn controller(mode: Mode, arm: &PlanarArm<2>) -> ControllerConfig<&PlanarArm<2>, 2, 2> {
    let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
    let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
    let mut cfg = ControllerConfig::new(arm, mode, gains, q0);
    cfg.solver = Solver::Ode3;
    cfg.sensor = SensorConfig {
        bias: Some(Vector::<2>::new(0.35, -0.6)),
        cutoff_hz: Some(20.0),
        keep_axes: Some([false, true]),
        max_force: Some(150.0),
        ..SensorConfig::default()
    };
    cfg.limits = Limits {
        max_velocity: Some(Vector::<2>::repeat(3.0)),
        max_acceleration: Some(Vector::<2>::repeat(100.0)),
    };
    cfg.max_dt = cfg.max_dt.max(2.0 * PERIOD);
    cfg
}

fn dynamic() -> PlanarPlant {
    let params = PlantParams::fum_scara();
    let controller = PositionController::new(
        params,
        PositionControllerConfig {
            law: PositionLaw::PdFeedforward,
            gains: PositionGains::uniform(40.0, 1.0),
        },
    )
    .unwrap();
    PlanarPlant::Dynamic {
        params,
        controller,
        solver: Solver::Ode4,
        plant_step: 1e-4,
        steps_per_period: 10,
    }
}

fn operator(noise: f64) -> ForceSource<'static> {
    ForceSource::Operator {
        hand: Hand::new(hand()),
        sensor: ForceSensor::new(sensor(noise)),
    }
}

fn looped<'a>(
    arm: &'a PlanarArm<2>,
    mode: Mode,
    plant: PlanarPlant,
    source: ForceSource<'a>,
) -> PlanarLoop<'a, &'a PlanarArm<2>> {
    PlanarLoop::new(PlanarLoopConfig {
        controller: controller(mode, arm),
        control_period: PERIOD,
        plant,
        source,
    })
    .unwrap()
}

#[test]
fn stepping_equals_running_bit_for_bit_and_the_step_allocates_nothing() {
    let arm = PlanarArm::fum_scara();
    let cycles = 3000;
    let mut a = looped(&arm, Mode::Joint(Method::Ldmm), dynamic(), operator(0.15));
    let mut b = looped(&arm, Mode::Joint(Method::Ldmm), dynamic(), operator(0.15));
    let (run, failure) = a.run(cycles);
    assert!(failure.is_none());
    assert_eq!(run.len(), cycles);
    let mut stepped = Vec::with_capacity(cycles);
    let allocs = allocations_in(|| {
        for _ in 0..cycles {
            stepped.push(b.step().unwrap());
        }
    });
    assert_eq!(allocs, 0, "the closed loop's step allocates");
    assert_eq!(run, stepped);
    assert_eq!(a.events(), b.events());
    // The operator pushed: the arm moved along −y and the force was felt.
    let last = run[1800];
    assert!((last.t - 1.801).abs() < 1e-12, "{}", last.t);
    assert!(last.force[1] < -5.0, "{}", last.force);
    assert!(last.x[1] < b.equilibrium_task()[1] - 0.02, "{}", last.x);
    assert_eq!(last.force[0], 0.0, "keep_axes drops x");
}

#[test]
fn ldmm_follows_the_cic_twin_on_an_ideal_plant_and_smm_does_not() {
    // LDMM's joint law is the CIC model mapped exactly (spec §3): with the arm following the
    // command exactly and no noise, its command and the twin differ by the two integrations'
    // truncation only. SMM's mapping drops the Jacobian's rate terms and departs by much more.
    let arm = PlanarArm::fum_scara();
    let max_gap = |method| {
        let mut l = looped(&arm, Mode::Joint(method), PlanarPlant::Ideal, operator(0.0));
        let (s, failure) = l.run(3000);
        assert!(failure.is_none());
        let gap = s.iter().map(|s| (s.x_cmd - s.x_twin).norm()).fold(0.0, f64::max);
        // The ideal plant is the command.
        assert!(s.iter().all(|s| s.q == s.q_cmd));
        let travel = s
            .iter()
            .map(|s| (s.x_twin - l.equilibrium_task()).norm())
            .fold(0.0, f64::max);
        (gap, travel)
    };
    let (ldmm, travel) = max_gap(Method::Ldmm);
    let (smm, _) = max_gap(Method::Smm);
    assert!(travel > 0.05, "the push moves the twin: {travel}");
    assert!(ldmm < 1e-9, "LDMM vs twin: {ldmm:e}");
    assert!(
        smm > 1e3 * ldmm && smm > 1e-6,
        "SMM vs twin: {smm:e}, LDMM {ldmm:e}"
    );
}

#[test]
fn a_log_of_the_operators_readings_replays_the_same_commands_on_an_ideal_plant() {
    // On an ideal plant the hand does not act on the arm, so replaying the raw readings the
    // operator produced gives the same controller input at every tick, hence the same run.
    let arm = PlanarArm::fum_scara();
    let cycles = 2500;
    let mut live = looped(&arm, Mode::Joint(Method::Cct), PlanarPlant::Ideal, operator(0.15));
    let (s, _) = live.run(cycles);
    // Sample k + 1 holds the reading taken at t_k = k T; a log sampled at the ticks
    // interpolates to exactly those readings.
    let t: Vec<f64> = (0..cycles).map(|k| k as f64 * PERIOD).collect();
    let f: Vec<Vector<2>> = s.iter().map(|s| s.force_raw).collect();
    let log = SampledForce::new(t, f).unwrap();
    let mut replay = looped(
        &arm,
        Mode::Joint(Method::Cct),
        PlanarPlant::Ideal,
        ForceSource::Log(&log),
    );
    let (r, _) = replay.run(cycles);
    assert_eq!(r.len(), s.len());
    for (a, b) in s.iter().zip(&r) {
        assert_eq!(a.q_cmd, b.q_cmd, "t = {}", a.t);
        assert_eq!(a.x_twin, b.x_twin, "t = {}", a.t);
    }
}

#[test]
fn bad_configurations_name_their_field() {
    let arm = PlanarArm::fum_scara();
    let field = |period: f64, hand: HandParams, substeps: usize| {
        let mut c = controller(Mode::Joint(Method::Ldmm), &arm);
        c.substeps = substeps;
        match PlanarLoop::new(PlanarLoopConfig {
            controller: c,
            control_period: period,
            plant: PlanarPlant::Ideal,
            source: ForceSource::Operator {
                hand: Hand::new(hand),
                sensor: ForceSensor::new(sensor(0.0)),
            },
        }) {
            Err(Error::InvalidParameter { field, .. }) => field,
            Err(e) => panic!("{e}"),
            Ok(_) => "accepted".into(),
        }
    };
    assert_eq!(field(PERIOD, hand(), 1), "accepted");
    assert_eq!(field(0.0, hand(), 1), "control_period");
    assert_eq!(field(f64::NAN, hand(), 1), "control_period");
    assert_eq!(
        field(
            PERIOD,
            HandParams {
                reach_time: 0.0,
                ..hand()
            },
            1
        ),
        "hand.reach_time"
    );
    assert_eq!(field(PERIOD, hand(), 0), "substeps");
}
