//! Six-axis sensing on the Panda's hand: the mount transforms a reading to the tip wrench and
//! back exactly, they transmit the same power for every twist (so moments are carried to the
//! right point), and with a 1 kg tool, rotating the wrist through many poses, the compensated
//! reading is exactly the operator's push while the tool's weight in the raw reading swings
//! by ±9.81 N (the weight is built from where the tool's centre of mass is in space, not from
//! the compensation's own formula).

use super::common::panda;
use impmap::control::wrench::{SensorMount, Tool, Wrench};
use impmap::robot::{so3, GRAVITY};
use impmap::{Error, Vector};

fn mount() -> SensorMount {
    SensorMount {
        rotation: so3::exp(&Vector::<3>::new(0.0, 0.0, -std::f64::consts::FRAC_PI_4)),
        offset: Vector::<3>::new(0.01, -0.02, -0.05),
    }
}

#[test]
fn mount_round_trip_and_power_are_exact() {
    let m = mount();
    m.validate().unwrap();
    let base_r_tip = so3::exp(&Vector::<3>::new(0.4, -1.1, 2.0));
    let w_s = Wrench::new(3.0, -4.0, 12.0, 0.2, -0.7, 0.05);
    let w = m.to_tip_in_base(&w_s, &base_r_tip);
    assert!((m.from_tip_in_base(&w, &base_r_tip) - w_s).amax() < 1e-14);
    // Power: a twist (v at the tip origin, ω) seen at the sensor origin is (v + ω × r, ω).
    let (v, omega) = (Vector::<3>::new(0.1, 0.3, -0.2), Vector::<3>::new(-0.5, 0.4, 0.9));
    let r = base_r_tip * m.offset;
    let rs = m.sensor_rotation(&base_r_tip);
    let v_s = rs.transpose() * (v + omega.cross(&r));
    let w_sv = rs.transpose() * omega;
    let p_tip = w.fixed_rows::<3>(0).dot(&v) + w.fixed_rows::<3>(3).dot(&omega);
    let p_sensor = w_s.fixed_rows::<3>(0).dot(&v_s) + w_s.fixed_rows::<3>(3).dot(&w_sv);
    assert!((p_tip - p_sensor).abs() < 1e-13, "{p_tip} vs {p_sensor}");
}

#[test]
fn a_rotating_wrist_with_a_1_kg_tool_reads_only_the_push_after_compensation() {
    let c = panda();
    let (m, tool) = (
        mount(),
        Tool {
            mass: 1.0,
            com: Vector::<3>::new(0.0, 0.01, 0.08),
        },
    );
    tool.validate().unwrap();
    let mut q = Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]);
    let (mut raw_max, mut comp_max): (f64, f64) = (0.0, 0.0);
    for k in 0..200 {
        let s = k as f64 * 0.05;
        q[4] = 1.5 * s.sin();
        q[5] = 1.7 + 1.2 * (0.7 * s).sin();
        q[6] = 0.8 + 2.5 * (0.3 * s).cos();
        let tip = c.pose(&q);
        let rs = m.sensor_rotation(&tip.rotation);
        // The tool's weight as a wrench at the tip origin, base axes, from where its centre of
        // mass is in space — independent of `Tool::gravity_wrench`.
        let com_base = tip.rotation * (m.offset + m.rotation * tool.com);
        let weight = GRAVITY * tool.mass;
        let m_tip = com_base.cross(&weight);
        let w_tool = Wrench::new(weight[0], weight[1], weight[2], m_tip[0], m_tip[1], m_tip[2]);
        // And an operator's push at the tip, which must come through untouched.
        let push = Wrench::new(2.0 * s.cos(), -5.0, 1.0, 0.1, 0.0, -0.3 * s.sin());
        let reading = m.from_tip_in_base(&(w_tool + push), &tip.rotation);
        raw_max = raw_max.max(
            (reading - m.from_tip_in_base(&push, &tip.rotation))
                .fixed_rows::<3>(0)
                .amax(),
        );
        let processed = m.to_tip_in_base(&tool.compensate(&reading, &rs, &GRAVITY), &tip.rotation);
        comp_max = comp_max.max((processed - push).amax());
    }
    assert!(
        raw_max > 5.0,
        "the raw reading must swing with the wrist: {raw_max}"
    );
    assert!(comp_max < 1e-14, "compensated {comp_max:e}");
}

#[test]
fn invalid_mounts_and_tools_name_their_field() {
    let bad = SensorMount {
        rotation: impmap::Matrix::<3, 3>::identity() * 2.0,
        ..SensorMount::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(Error::InvalidParameter { field, .. }) if field == "rotation"
    ));
    let flip = SensorMount {
        rotation: -impmap::Matrix::<3, 3>::identity(),
        ..SensorMount::default()
    };
    assert!(matches!(
        flip.validate(),
        Err(Error::InvalidParameter { field, .. }) if field == "rotation"
    ));
    let t = Tool {
        mass: -1.0,
        com: Vector::zeros(),
    };
    assert!(matches!(
        t.validate(),
        Err(Error::InvalidParameter { field, .. }) if field == "mass"
    ));
}
