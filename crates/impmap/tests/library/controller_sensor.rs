//! Force sensor processing: low-pass step response, dead-band, axis selection, rotation, bias
//! and tare, range check, and their order of operations.

use impmap::control::{
    Controller, ControllerConfig, ForcePipeline, Input, Mode, Output, Rejection, SensorConfig,
};
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Error, Matrix, Vector};
use std::f64::consts::{FRAC_PI_2, TAU};

fn v(x: f64, y: f64) -> Vector<2> {
    Vector::<2>::new(x, y)
}

fn rot(angle: f64) -> Matrix<2, 2> {
    let (s, c) = angle.sin_cos();
    Matrix::<2, 2>::new(c, -s, s, c)
}

#[test]
fn low_pass_step_response_is_one_minus_exp_at_every_sample() {
    let fc = 4.0;
    let tau = 1.0 / (TAU * fc);
    let mut p = ForcePipeline::new(SensorConfig {
        cutoff_hz: Some(fc),
        ..SensorConfig::default()
    })
    .unwrap();
    assert!((p.filter_time_constant().unwrap() - tau).abs() < 1e-15);
    // Irregular cycle times: the discretisation uses the actual dt.
    let mut t = 0.0;
    for k in 0..400 {
        let dt = 1e-3 * (1.0 + 0.5 * ((k * 31) % 7) as f64 / 7.0);
        let y = p.process(&v(10.0, -2.0), dt).unwrap();
        t += dt;
        let expected = 1.0 - (-t / tau).exp();
        assert!(
            (y[0] - 10.0 * expected).abs() < 1e-12,
            "k {k}: {} vs {}",
            y[0],
            10.0 * expected
        );
        assert!((y[1] + 2.0 * expected).abs() < 1e-12);
    }
}

#[test]
fn dead_band_is_continuous_and_removes_small_forces() {
    let mut p = ForcePipeline::new(SensorConfig {
        dead_band: Some(v(1.0, 0.5)),
        ..SensorConfig::default()
    })
    .unwrap();
    let cases = [
        (v(3.0, -2.0), v(2.0, -1.5)),
        (v(-0.99, 0.49), v(0.0, 0.0)),
        (v(-1.5, 0.5), v(-0.5, 0.0)),
        (v(1.0 + 1e-9, -0.5 - 1e-9), v(1e-9, -1e-9)),
    ];
    for (raw, expected) in cases {
        let f = p.process(&raw, 1e-3).unwrap();
        assert!((f - expected).amax() < 1e-15, "{raw} -> {f}, expected {expected}");
    }
}

#[test]
fn axis_selection_zeroes_the_other_axes() {
    let mut p = ForcePipeline::new(SensorConfig::default().with_only_axis(1)).unwrap();
    assert_eq!(p.process(&v(7.0, -3.0), 1e-3).unwrap(), v(0.0, -3.0));
    let mut p = ForcePipeline::new(SensorConfig::default().with_only_axis(0)).unwrap();
    assert_eq!(p.process(&v(7.0, -3.0), 1e-3).unwrap(), v(7.0, 0.0));
}

#[test]
fn rotation_bias_and_mask_apply_in_the_documented_order() {
    // Bias in the sensor frame, then rotation to the base frame, then the base-axis mask.
    let mut p = ForcePipeline::new(SensorConfig {
        bias: Some(v(1.0, 0.0)),
        rotation: Some(rot(FRAC_PI_2)),
        ..SensorConfig::default().with_only_axis(1)
    })
    .unwrap();
    // Sensor (3, 5) − bias (1, 0) = (2, 5); rotated by +90°: (−5, 2); keep base y: (0, 2).
    let f = p.process(&v(3.0, 5.0), 1e-3).unwrap();
    assert!((f - v(0.0, 2.0)).amax() < 1e-15, "{f}");
}

#[test]
fn rotation_preserves_magnitude_and_turns_components() {
    let mut p = ForcePipeline::new(SensorConfig {
        rotation: Some(rot(0.3)),
        ..SensorConfig::default()
    })
    .unwrap();
    let f = p.process(&v(2.0, 0.0), 1e-3).unwrap();
    assert!((f - v(2.0 * 0.3f64.cos(), 2.0 * 0.3f64.sin())).amax() < 1e-15);
}

#[test]
fn tare_uses_the_current_reading() {
    let mut p = ForcePipeline::new(SensorConfig::default()).unwrap();
    assert_eq!(p.tare(), None, "no reading yet");
    let offset = v(0.7, -1.9);
    p.process(&offset, 1e-3).unwrap();
    assert_eq!(p.tare(), Some(offset));
    let f = p.process(&(offset + v(-4.0, 2.5)), 1e-3).unwrap();
    assert!((f - v(-4.0, 2.5)).amax() < 1e-15);
    // A rejected reading is not remembered for tare.
    assert_eq!(p.process(&v(f64::NAN, 0.0), 1e-3), Err(Rejection::NonFinite));
    assert_eq!(p.tare(), Some(offset + v(-4.0, 2.5)));
}

#[test]
fn out_of_range_readings_are_rejected_and_skip_the_filter() {
    let mut p = ForcePipeline::new(SensorConfig {
        max_force: Some(50.0),
        cutoff_hz: Some(10.0),
        bias: Some(v(0.0, 30.0)),
        ..SensorConfig::default()
    })
    .unwrap();
    // 70 N raw but 40 N after bias removal: accepted.
    let a = p.process(&v(0.0, 70.0), 1e-3).unwrap();
    match p.process(&v(60.0, 30.0), 1e-3) {
        Err(Rejection::OverLimit { magnitude }) => assert!((magnitude - 60.0).abs() < 1e-12),
        other => panic!("{other:?}"),
    }
    // The filter state is as if the rejected sample had not come: one more 40 N step.
    let b = p.process(&v(0.0, 70.0), 1e-3).unwrap();
    let mut q = ForcePipeline::new(SensorConfig {
        cutoff_hz: Some(10.0),
        ..SensorConfig::default()
    })
    .unwrap();
    assert_eq!(q.process(&v(0.0, 40.0), 1e-3).unwrap(), a);
    assert_eq!(q.process(&v(0.0, 40.0), 1e-3).unwrap(), b);
    assert_eq!(p.process(&v(0.0, 1.0), 0.0), Err(Rejection::InvalidDt));
}

#[test]
fn invalid_sensor_configs_name_their_field() {
    let field = |cfg: SensorConfig<2>| match ForcePipeline::new(cfg) {
        Err(Error::InvalidParameter { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    // Paths are relative to the sensor configuration (a controller puts `sensor.` in front),
    // with the offending component of a vector.
    let d = SensorConfig::<2>::default();
    assert_eq!(
        field(SensorConfig {
            bias: Some(v(f64::NAN, 0.0)),
            ..d
        }),
        "bias[0]"
    );
    let sheared = Matrix::<2, 2>::new(1.0, 0.1, 0.0, 1.0);
    assert_eq!(
        field(SensorConfig {
            rotation: Some(sheared),
            ..d
        }),
        "rotation"
    );
    let reflection = Matrix::<2, 2>::new(1.0, 0.0, 0.0, -1.0);
    assert_eq!(
        field(SensorConfig {
            rotation: Some(reflection),
            ..d
        }),
        "rotation"
    );
    assert_eq!(
        field(SensorConfig {
            cutoff_hz: Some(0.0),
            ..d
        }),
        "cutoff_hz"
    );
    assert_eq!(
        field(SensorConfig {
            cutoff_hz: Some(f64::INFINITY),
            ..d
        }),
        "cutoff_hz"
    );
    assert_eq!(
        field(SensorConfig {
            dead_band: Some(v(-0.1, 0.0)),
            ..d
        }),
        "dead_band[0]"
    );
    assert_eq!(
        field(SensorConfig {
            keep_axes: Some([false; 2]),
            ..d
        }),
        "keep_axes"
    );
    assert_eq!(field(d.with_only_axis(2)), "keep_axes");
    assert_eq!(
        field(SensorConfig {
            max_force: Some(-1.0),
            ..d
        }),
        "max_force"
    );
    // A proper rotation passes.
    assert!(ForcePipeline::new(SensorConfig {
        rotation: Some(rot(2.0)),
        ..d
    })
    .is_ok());
}

#[test]
fn the_controller_is_driven_by_the_processed_force() {
    let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
    let q0 = Vector::<2>::new(0.0, FRAC_PI_2);
    let sensor = SensorConfig {
        cutoff_hz: Some(15.0),
        dead_band: Some(v(0.2, 0.2)),
        rotation: Some(rot(-0.4)),
        bias: Some(v(0.1, 0.3)),
        ..SensorConfig::default().with_only_axis(1)
    };
    let mut cfg = ControllerConfig::new(PlanarArm::fum_scara(), Mode::Joint(Method::Ldmm), gains, q0);
    cfg.sensor = sensor;
    let mut ctrl = Controller::new(cfg).unwrap();
    let mut p = ForcePipeline::new(sensor).unwrap();
    let mut out = Output::default();
    for k in 0..2000 {
        let raw = v(3.0 * (k as f64 * 0.01).sin(), -8.0);
        ctrl.update(&Input::new(raw, 1e-3), &mut out);
        assert_eq!(out.force, p.process(&raw, 1e-3).unwrap());
        assert_eq!(out.force[0], 0.0);
    }
    // With only base y kept, LDMM (= CIC) moves the tip along y only.
    assert!(
        (out.x_cmd[0] - 0.4).abs() < 1e-9 && out.x_cmd[1] < 0.25,
        "{}",
        out.x_cmd
    );
}
