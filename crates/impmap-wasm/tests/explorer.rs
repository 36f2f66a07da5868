//! The explorer's engine on the host: the canonical state runs the canonical scenario, bad
//! states come back as messages naming the control, and the exported TOML reads back to the
//! same state.

use impmap_wasm::state::{validate, State};
use impmap_wasm::{run, toml, Explorer};

#[test]
fn canonical_state_runs_the_canonical_scenario() {
    let setup = validate(&State::canonical()).expect("valid");
    assert_eq!(setup.steps, 200_000);
    assert_eq!(setup.stride, 100);
    let out = run::run(&setup).expect("runs");
    assert_eq!(out.summary.samples, 2001);
    let ldmm = &out.summary.models["LDMM"];
    let smm = &out.summary.models["SMM"];
    assert!(ldmm.max_error_norm < 1e-9, "{}", ldmm.max_error_norm);
    assert!(smm.max_error_norm > 1e-3, "{}", smm.max_error_norm);
    assert_eq!(ldmm.windows.len(), 2);
    assert!(out.series.columns.iter().all(|c| c.len() == 2001));
}

#[test]
fn bad_states_name_the_control_and_keep_the_previous_run() {
    let mut ex = Explorer::new();
    let ok = ex.run_state(&State::canonical().to_json()).expect("runs");
    assert!(ok.starts_with(r#"{"ok":true"#));
    let before = ex.data();

    let mut s = State::canonical();
    s.gains.mass[0][0] = -1.0;
    let e = ex.run_state(&s.to_json()).unwrap_err();
    assert_eq!(e.field, "gains.mass");
    assert!(e.message.contains("positive definite"), "{}", e.message);
    assert_eq!(ex.data(), before, "the previous run is kept");

    let e = ex.run_state("{\"robot\": 3").unwrap_err();
    assert_eq!(e.field, "state");
    let reply = ex.run("not json");
    assert!(reply.starts_with(r#"{"ok":false"#), "{reply}");

    let mut s = State::canonical();
    s.equilibrium_deg = [0.0, 0.0];
    assert_eq!(validate(&s).unwrap_err().field, "equilibrium_deg");
    let mut s = State::canonical();
    s.step = 1e-7;
    assert_eq!(validate(&s).unwrap_err().field, "step");
    let mut s = State::canonical();
    s.force[1].start = 30.0;
    assert_eq!(validate(&s).unwrap_err().field, "force[1].start");
    let mut s = State::canonical();
    s.solver = "rk45".into();
    assert_eq!(validate(&s).unwrap_err().field, "solver");
    // A step that would let the stiffest mode grow a thousandfold is refused, as by `impmap
    // check`; a milder excess is a warning.
    let mut s = State::canonical();
    s.gains.stiffness = [[1e5, 0.0], [0.0, 1e5]];
    s.solver = "ode4".into();
    s.step = 0.05;
    let e = validate(&s).unwrap_err();
    assert_eq!(e.field, "step");
    assert!(e.message.contains("stability limit"), "{}", e.message);
    let mut s = State::canonical();
    s.force[0].duration = 2e-4;
    let setup = validate(&s).expect("a short pulse is a warning");
    assert!(
        setup.warnings.iter().any(|w| w.contains("pulse 1")),
        "{:?}",
        setup.warnings
    );
}

#[test]
fn exported_toml_holds_the_state_exactly() {
    let mut s = State::canonical();
    s.robot.kind = "planar-2r".into();
    s.robot.link_lengths = Some([0.45, 0.3333333333333333]);
    s.equilibrium_deg = [12.345678901234567, 77.0];
    s.gains.stiffness = [[150.0, 20.5], [20.5, 80.0]];
    s.gains.damping_ratio = Some(0.7);
    s.force[0].shape = "trapezoid".into();
    s.force[0].rise = Some(0.5);
    s.force[0].direction = [0.1, -0.9];
    s.force[1].amplitude = 1e-7;
    s.step = 2.5e-4;
    s.end_time = 19.99;
    let text = toml::scenario_toml(&s).expect("valid");
    let v: ::toml::Value = ::toml::from_str(&text).expect("TOML");
    let f = |p: &str| -> f64 {
        let mut cur = &v;
        for k in p.split('.') {
            cur = match k.parse::<usize>() {
                Ok(i) => &cur[i],
                Err(_) => &cur[k],
            };
        }
        cur.as_float().unwrap_or_else(|| panic!("{p}: {cur:?}"))
    };
    assert_eq!(f("robot.link_lengths.1"), 0.3333333333333333);
    assert_eq!(f("equilibrium.joints.0"), 12.345678901234567);
    assert_eq!(f("gains.stiffness.0.1"), 20.5);
    assert_eq!(f("force.segments.0.rise"), 0.5);
    assert_eq!(f("force.segments.1.amplitude"), 1e-7);
    assert_eq!(f("simulation.step"), 2.5e-4);
    assert_eq!(f("simulation.end_time"), 19.99);
    // D_x from ζ is written as the matrix the run used.
    let g = impmap_wasm::state::effective_gains(&s.gains).unwrap();
    assert_eq!(f("gains.damping.0.1"), g.damping()[(0, 1)]);
    assert_eq!(f("gains.damping.1.1"), g.damping()[(1, 1)]);
}

#[test]
fn numbers_read_back_exactly() {
    for x in [
        0.0,
        -0.0,
        1.0,
        20.0,
        1e-4,
        0.1 + 0.2,
        1e-300,
        1.7976931348623157e308,
        -3.5e-6,
        123456.789,
        1e15,
        5e-324,
    ] {
        let s = toml::number(x);
        let v: ::toml::Value = ::toml::from_str(&format!("x = {s}")).unwrap_or_else(|e| panic!("{s}: {e}"));
        assert_eq!(v["x"].as_float(), Some(x), "{s}");
    }
}

#[test]
fn extreme_values_come_back_as_results_or_messages() {
    use impmap_wasm::state::RobotState;
    let mut ex = Explorer::new();
    let planar = |link_lengths| RobotState {
        kind: "planar-2r".into(),
        link_lengths,
    };
    let cases: Vec<fn(&mut State)> = vec![
        |s| s.force[0].amplitude = 1e300,
        |s| s.gains.stiffness = [[1e300, 0.0], [0.0, 1e300]],
        |s| s.gains.mass = [[1e-300, 0.0], [0.0, 1e-300]],
        |s| s.step = s.end_time,
        |s| s.end_time = 1e-300,
        |s| s.gains.damping_ratio = Some(-1.0),
        |s| s.gains.damping_ratio = Some(1e300),
        |s| s.force[0].direction = [0.0, 0.0],
        |s| s.force[0].shape = "trapezoid".into(),
        |s| s.equilibrium_deg = [1e300, 90.0],
        |s| s.singularity_threshold = 1.0,
        |s| s.force.clear(),
    ];
    let mut states: Vec<State> = cases
        .iter()
        .map(|change| {
            let mut s = State::canonical();
            s.end_time = 2.0;
            s.force.truncate(1);
            s.force[0].duration = 1.0;
            change(&mut s);
            s
        })
        .collect();
    for ls in [Some([1e-300, 1e300]), None] {
        let mut s = State::canonical();
        s.robot = planar(ls);
        states.push(s);
    }
    for (k, s) in states.iter().enumerate() {
        let reply = ex.run(&s.to_json());
        assert!(reply.starts_with(r#"{"ok":"#), "case {k}: {reply}");
    }
    for text in [
        "",
        "null",
        "[]",
        "{}",
        r#"{"robot":{"kind":"fum-scara"}}"#,
        "1e999",
    ] {
        assert!(ex.run(text).starts_with(r#"{"ok":false"#), "{text}");
    }
}

/// The core's field paths map to the explorer's field names: the element of a gain matrix to
/// the matrix's control group, an indexed link length to the lengths, a pulse's field under
/// its pulse.
#[test]
fn core_paths_name_the_explorer_fields() {
    use impmap_wasm::state::field_of;
    // (c) A gain matrix: the core names the element (`mass[0][1]`), the page the matrix.
    let mut s = State::canonical();
    s.gains.mass[0][1] = f64::NAN;
    let e = validate(&s).unwrap_err();
    assert_eq!(e.field, "gains.mass");
    assert!(e.message.contains("non-finite element"), "{}", e.message);
    let mut imp = impmap::CartesianImpedance::<2>::diagonal([1.0; 2], [1.0; 2], [1.0; 2]);
    imp.damping[(1, 0)] = f64::INFINITY;
    let core = impmap::CartesianGains::new(imp).unwrap_err();
    assert_eq!(core.field().unwrap(), &"damping[1][0]");
    assert_eq!(field_of(&core, "gains"), "gains.damping");
    // (b) An indexed value: the second link length.
    let mut s = State::canonical();
    s.robot.kind = "planar-2r".into();
    s.robot.link_lengths = Some([0.4, -0.3]);
    let e = validate(&s).unwrap_err();
    assert_eq!(e.field, "robot.link_lengths");
    assert!(e.message.contains("link 2 has length -0.3"), "{}", e.message);
    let core = impmap::robot::PlanarArm::new([0.4, -0.3]).unwrap_err();
    assert_eq!(core.field().unwrap(), &"link_lengths[1]");
    // (a) A nested field: a pulse's rise time under its pulse.
    let mut s = State::canonical();
    s.force[1].shape = "trapezoid".into();
    s.force[1].rise = Some(f64::NAN);
    assert_eq!(validate(&s).unwrap_err().field, "force[1].rise");
    // A path the state has no part for: the part itself.
    assert_eq!(field_of(&impmap::Error::SingularMass, "gains"), "gains");
}
