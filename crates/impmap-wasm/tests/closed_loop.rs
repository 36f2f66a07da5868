//! The page's closed loop on the host: its samples are those of `PlanarLoop` built by hand
//! from the same values and stepped directly, bit for bit, whatever the number of cycles per
//! call; its defaults are the embedded experiment's; bad values are refused by name.

use impmap::control::{ControllerConfig, Limits, Mode, SensorConfig};
use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, CartesianImpedance, Matrix, Vector};
use impmap_sim::operator::{ForceSensor, Hand, HandParams, SensorParams};
use impmap_sim::planar::{ForceSource, PlanarLoop, PlanarLoopConfig, PlanarPlant};
use impmap_wasm::closed_loop::{push_sample, ClosedLoop, LoopOptions, COLUMNS};
use impmap_wasm::state::State;
use impmap_wasm::LoopEngine;

const EXPERIMENT: &str = include_str!("../../../scenarios/paper-experiment.toml");

fn pair(v: &toml::Value) -> [f64; 2] {
    let a = v.as_array().expect("array");
    [a[0].as_float().expect("number"), a[1].as_float().expect("number")]
}

/// The embedded experiment's `[operator]` and `[sensor]` tables, read from the file.
fn experiment_hand_and_sensor() -> (HandParams, SensorParams) {
    let doc: toml::Table = EXPERIMENT.parse().expect("the experiment file parses");
    let op = doc["operator"].as_table().expect("[operator]");
    let n = |k: &str| op[k].as_float().unwrap_or_else(|| panic!("operator.{k}"));
    let d = pair(&op["direction"]);
    let hand = HandParams {
        direction: Vector::<2>::new(d[0], d[1]),
        stiffness: n("stiffness"),
        damping: n("damping"),
        lateral_stiffness: n("lateral_stiffness"),
        lateral_damping: n("lateral_damping"),
        start: n("start"),
        reach_time: n("reach_time"),
        reach: n("reach"),
        hold_time: n("hold_time"),
        release_time: n("release_time"),
        retract: n("retract"),
    };
    let s = doc["sensor"].as_table().expect("[sensor]");
    let (b, sd) = (pair(&s["bias"]), pair(&s["noise_std"]));
    let sensor = SensorParams {
        bias: Vector::<2>::new(b[0], b[1]),
        noise_std: Vector::<2>::new(sd[0], sd[1]),
        seed: s["seed"].as_integer().expect("seed") as u64,
    };
    (hand, sensor)
}

#[test]
fn defaults_are_the_embedded_experiments() {
    let (hand, sensor) = experiment_hand_and_sensor();
    let o = LoopOptions::from_json("{}").expect("defaults");
    assert_eq!(o.hand.params(), hand);
    assert_eq!(o.sensor.bias, [sensor.bias[0], sensor.bias[1]]);
    assert_eq!(o.sensor.noise_std, [sensor.noise_std[0], sensor.noise_std[1]]);
    assert_eq!(o.sensor.seed, sensor.seed);
    let doc: toml::Table = EXPERIMENT.parse().expect("parses");
    let period = doc["plant"]["control_period"].as_float().expect("control_period");
    assert_eq!(o.control_period, period);
    assert_eq!(LoopOptions::from_json("").expect("empty"), o);
}

/// The loop of the canonical explorer state in `method`, built by hand (the state's FUM SCARA,
/// gains, θ₀ = (0°, 90°), ode3; the experiment's hand, sensor and processing; ideal plant).
fn direct(method: Method) -> PlanarLoop<'static, PlanarArm<2>> {
    let diag = |a: f64| Matrix::<2, 2>::new(a, 0.0, 0.0, a);
    let gains = CartesianGains::new(CartesianImpedance {
        mass: diag(10.0),
        damping: diag(100.0),
        stiffness: diag(100.0),
    })
    .expect("gains");
    let q0 = Vector::<2>::new(0.0, 90.0 * (std::f64::consts::PI / 180.0));
    let (hand, sensor) = experiment_hand_and_sensor();
    let mut cfg = ControllerConfig::new(PlanarArm::fum_scara(), Mode::Joint(method), gains, q0);
    cfg.solver = Solver::Ode3;
    cfg.singularity_threshold = impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
    cfg.sensor = SensorConfig {
        bias: Some(sensor.bias),
        cutoff_hz: Some(20.0),
        keep_axes: Some([false, true]),
        max_force: Some(150.0),
        ..SensorConfig::default()
    };
    cfg.limits = Limits {
        max_velocity: Some(Vector::<2>::new(3.0, 3.0)),
        max_acceleration: Some(Vector::<2>::new(100.0, 100.0)),
    };
    cfg.max_dt = cfg.max_dt.max(2e-3);
    PlanarLoop::new(PlanarLoopConfig {
        controller: cfg,
        control_period: 1e-3,
        plant: PlanarPlant::Ideal,
        source: ForceSource::Operator {
            hand: Hand::new(hand),
            sensor: ForceSensor::new(sensor),
        },
    })
    .expect("the loop builds")
}

fn options(method: &str) -> String {
    format!(r#"{{"method": "{method}"}}"#)
}

#[test]
fn samples_are_planar_loops_bit_for_bit() {
    let state = State::canonical().to_json();
    for method in [Method::Smm, Method::Ldmm] {
        let mut reference = direct(method);
        let mut expected = Vec::new();
        push_sample(&mut expected, &reference.initial_sample());
        for _ in 0..2500 {
            push_sample(&mut expected, &reference.step().expect("steps"));
        }

        let mut lp = ClosedLoop::new();
        let mut got = lp.start(&state, &options(method.name())).expect("starts");
        // Uneven calls: the loop carries on where the last call stopped.
        for n in [1, 499, 1000, 1000] {
            let rows = lp.step(n);
            assert_eq!(rows.len(), n * COLUMNS.len());
            got.extend(rows);
        }
        assert_eq!(lp.cycles(), 2500);
        assert_eq!(lp.failure(), None);
        assert_eq!(got.len(), expected.len());
        for (i, (a, b)) in got.iter().zip(&expected).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{}: sample {} column {}",
                method.name(),
                i / COLUMNS.len(),
                COLUMNS[i % COLUMNS.len()]
            );
        }
        // The hand is pushing by 2.5 s: the force is not zero.
        let last = &got[got.len() - COLUMNS.len()..];
        assert!(last[2] < -1.0, "force_y = {}", last[2]);
    }
}

/// `max ‖X(θ_cmd) − X_twin‖` over `cycles` cycles of `method` on the canonical state.
fn max_command_to_twin(method: &str, cycles: usize) -> f64 {
    let mut lp = ClosedLoop::new();
    lp.start(&State::canonical().to_json(), &options(method))
        .expect("starts");
    let rows = lp.step(cycles);
    rows.chunks(COLUMNS.len())
        .map(|r| (r[3] - r[5]).hypot(r[4] - r[6]))
        .fold(0.0, f64::max)
}

#[test]
fn ldmm_follows_its_twin_and_smm_does_not() {
    // Through the reach and into the hold (the page's button runs these 5 s).
    let ldmm = max_command_to_twin("ldmm", 5000);
    let smm = max_command_to_twin("smm", 5000);
    assert!(ldmm < 1e-6, "LDMM: {ldmm:e} m");
    assert!(smm > 1e-4, "SMM: {smm:e} m");
}

#[test]
fn bad_values_are_refused_by_name_and_keep_the_loop() {
    let state = State::canonical().to_json();
    let mut lp = ClosedLoop::new();
    lp.start(&state, "{}").expect("starts");
    let before = lp.step(10);
    assert_eq!(lp.cycles(), 10);

    let cases = [
        (
            state.clone(),
            r#"{"hand": {"stiffness": -1}}"#,
            "loop.hand.stiffness",
        ),
        (
            state.clone(),
            r#"{"sensor": {"noise_std": [-1, 0]}}"#,
            "loop.sensor.noise_std",
        ),
        (state.clone(), r#"{"control_period": 0}"#, "loop.control_period"),
        (state.clone(), r#"{"method": "xyz"}"#, "loop.method"),
        (state.clone(), r#"{"hands": {}}"#, "loop"),
        (state.replace("\"ode3\"", "\"ode9\""), "{}", "solver"),
    ];
    for (s, o, field) in cases {
        let e = lp.start(&s, o).expect_err(o);
        assert_eq!(e.field, field, "{o}: {}", e.message);
        assert!(!e.message.is_empty());
    }
    let mut bad = State::canonical();
    bad.gains.mass[0][0] = -1.0;
    let e = lp.start(&bad.to_json(), "{}").expect_err("bad mass");
    assert_eq!(e.field, "gains.mass");

    // The loop built first is still there and carries on.
    assert_eq!(lp.cycles(), 10);
    let mut fresh = ClosedLoop::new();
    fresh.start(&state, "{}").expect("starts");
    let mut all = fresh.step(11);
    let tail = all.split_off(10 * COLUMNS.len());
    assert_eq!(all, before);
    assert_eq!(lp.step(1), tail);

    // The page's entry point answers JSON.
    let mut engine = LoopEngine::new();
    let reply = engine.start(&state, r#"{"hand": {"reach": "far"}}"#);
    assert!(reply.starts_with(r#"{"ok":false,"field":"loop""#), "{reply}");
    let reply = engine.start(&state, r#"{"hand": {"reach": 0}}"#);
    assert!(reply.contains(r#""field":"loop.hand.reach""#), "{reply}");
    assert!(engine.step(5).is_empty(), "no loop yet");
    let reply = engine.start(&state, "");
    let reply: serde_json::Value = serde_json::from_str(&reply).expect("JSON");
    assert_eq!(reply["ok"], true);
    assert_eq!(reply["columns"], serde_json::json!(COLUMNS));
    assert_eq!(reply["initial"].as_array().map(Vec::len), Some(COLUMNS.len()));
    assert_eq!(engine.step(3).len(), 3 * COLUMNS.len());
    assert_eq!(engine.cycles(), 3);
    assert_eq!(engine.failure(), "");
}
