//! Invalid plant, gain and timing configurations give typed errors naming the field; a bad
//! command or a diverging plant leaves the robot unchanged.

use impmap::integrate::{PhaseState, Solver};
use impmap::plant::{
    JointCommand, LinkInertia, PlantParams, PositionController, PositionControllerConfig, PositionGains,
    PositionLaw, RobotSim, SimTiming,
};
use impmap::{Error, Vector};

fn field_of<T: std::fmt::Debug>(r: Result<T, Error>) -> impmap::FieldPath {
    match r {
        Err(Error::InvalidParameter { field, .. }) => field,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

fn rest() -> PhaseState<2> {
    PhaseState::new(Vector::<2>::new(0.0, 1.5), Vector::zeros())
}

#[test]
fn invalid_plant_parameters_name_the_field() {
    let ok = PlantParams::fum_scara();
    assert!(ok.validate().is_ok());
    type Edit = fn(&mut PlantParams);
    let cases: [(Edit, &str); 16] = [
        (|p| p.link_lengths[1] = 0.0, "link_lengths"),
        (|p| p.link_lengths[0] = f64::NAN, "link_lengths"),
        (|p| p.links[0].mass = 0.0, "links[0].mass"),
        (|p| p.links[1].mass = -3.5, "links[1].mass"),
        (
            |p| p.links[1].com_distance = f64::INFINITY,
            "links[1].com_distance",
        ),
        (|p| p.links[0].inertia = -0.01, "links[0].inertia"),
        (|p| p.joints[1].armature = -1e-3, "joints[1].armature"),
        (|p| p.joints[0].viscous = -0.1, "joints[0].viscous"),
        (|p| p.joints[1].coulomb = -0.3, "joints[1].coulomb"),
        (|p| p.joints[0].torque_limit = 0.0, "joints[0].torque_limit"),
        (|p| p.joints[1].torque_limit = -5.0, "joints[1].torque_limit"),
        (|p| p.joints[1].torque_limit = f64::NAN, "joints[1].torque_limit"),
        (|p| p.coulomb_smoothing = 0.0, "coulomb_smoothing"),
        (|p| p.coulomb_smoothing = f64::INFINITY, "coulomb_smoothing"),
        // A link with no inertia about its joint makes M singular.
        (
            |p| {
                p.links[1].com_distance = 0.0;
                p.links[1].inertia = 0.0;
                p.joints[1].armature = 0.0;
            },
            "links[1].inertia",
        ),
        (
            |p| {
                p.links[0].com_distance = 0.0;
                p.links[0].inertia = 0.0;
                p.joints[0].armature = 0.0;
            },
            "links[0].inertia",
        ),
    ];
    for (edit, field) in cases {
        let mut p = ok;
        edit(&mut p);
        assert_eq!(field_of(p.validate()), field);
        assert_eq!(
            field_of(PlantParams::new(
                p.link_lengths,
                p.links,
                p.joints,
                p.coulomb_smoothing
            )),
            field
        );
        // Every constructor that takes parameters checks them.
        assert_eq!(field_of(PositionController::new(p, Default::default())), field);
        let ctrl = PositionController::new(ok, Default::default()).unwrap();
        assert_eq!(
            field_of(RobotSim::new(p, ctrl, SimTiming::default(), rest())),
            field
        );
    }
    // Limits may be infinite (no limit) and friction zero.
    let p = ok.without_torque_limits().without_friction();
    assert!(p.validate().is_ok());
}

#[test]
fn invalid_link_shapes_name_the_argument() {
    assert_eq!(field_of(LinkInertia::rod_with_tip_mass(0.0, 1.0, 1.0)), "length");
    assert_eq!(
        field_of(LinkInertia::rod_with_tip_mass(0.3, -1.0, 1.0)),
        "rod_mass"
    );
    assert_eq!(
        field_of(LinkInertia::rod_with_tip_mass(0.3, 1.0, f64::NAN)),
        "tip_mass"
    );
    assert_eq!(
        field_of(LinkInertia::rod_with_tip_mass(0.3, 0.0, 0.0)),
        "rod_mass"
    );
}

#[test]
fn invalid_gains_name_the_field() {
    let p = PlantParams::fum_scara();
    let with = |g: PositionGains| {
        PositionController::new(
            p,
            PositionControllerConfig {
                gains: g,
                ..Default::default()
            },
        )
    };
    assert_eq!(
        field_of(with(PositionGains::uniform(0.0, 1.0))),
        "natural_frequency"
    );
    assert_eq!(
        field_of(with(PositionGains::uniform(-10.0, 1.0))),
        "natural_frequency"
    );
    assert_eq!(
        field_of(with(PositionGains::uniform(f64::NAN, 1.0))),
        "natural_frequency"
    );
    assert_eq!(field_of(with(PositionGains::uniform(50.0, 0.0))), "damping_ratio");
    let mut g = PositionGains::default();
    g.damping_ratio[1] = f64::INFINITY;
    assert_eq!(field_of(with(g)), "damping_ratio");
}

#[test]
fn control_period_must_be_a_multiple_of_the_plant_step() {
    let t = |h: f64, tc: f64| SimTiming {
        plant_step: h,
        control_period: tc,
        solver: Solver::Ode4,
    };
    assert_eq!(t(1e-4, 1e-3).steps_per_period(), Ok(10));
    assert_eq!(t(1e-4, 1e-4).steps_per_period(), Ok(1));
    assert_eq!(t(2.5e-4, 1e-3).steps_per_period(), Ok(4));
    // 0.1 ms × 10 computed in floating point is not exactly 1 ms; within 1e-9 relative it is.
    assert_eq!(t(0.1e-3, 1e-3 * (1.0 + 5e-10)).steps_per_period(), Ok(10));
    assert_eq!(
        field_of(t(1e-4, 1e-3 * (1.0 + 1e-8)).steps_per_period()),
        "control_period"
    );
    assert_eq!(field_of(t(3e-4, 1e-3).steps_per_period()), "control_period");
    assert_eq!(field_of(t(1e-4, 1.5e-4).steps_per_period()), "control_period");
    assert_eq!(field_of(t(1e-3, 1e-4).steps_per_period()), "control_period");
    assert_eq!(field_of(t(1e-4, 0.0).steps_per_period()), "control_period");
    assert_eq!(field_of(t(0.0, 1e-3).steps_per_period()), "plant_step");
    assert_eq!(field_of(t(f64::NAN, 1e-3).steps_per_period()), "plant_step");

    let p = PlantParams::fum_scara();
    let ctrl = PositionController::new(p, Default::default()).unwrap();
    assert_eq!(
        field_of(RobotSim::new(p, ctrl, t(3e-4, 1e-3), rest())),
        "control_period"
    );
    assert_eq!(
        field_of(RobotSim::ideal(-1e-3, Vector::zeros())),
        "control_period"
    );
    let bad = PhaseState::new(Vector::<2>::new(f64::NAN, 0.0), Vector::zeros());
    assert_eq!(
        field_of(RobotSim::new(p, ctrl, SimTiming::default(), bad)),
        "initial"
    );
}

#[test]
fn bad_command_or_divergence_leaves_the_robot_unchanged() {
    let p = PlantParams::fum_scara();
    let ctrl = PositionController::new(p, Default::default()).unwrap();
    let mut sim = RobotSim::new(p, ctrl, SimTiming::default(), rest()).unwrap();
    let target = JointCommand::hold(Vector::<2>::new(0.05, 1.4));
    for _ in 0..10 {
        sim.step(&target).unwrap();
    }
    let before = sim;
    let mut nan = target;
    nan.acc[1] = f64::NAN;
    assert_eq!(
        sim.step(&nan),
        Err(Error::NonFinite {
            what: "joint command"
        })
    );
    assert_eq!(sim, before);
    // The robot carries on from where it was.
    let mut twin = before;
    assert_eq!(sim.step(&target), twin.step(&target));

    // A spinning arm under pure PD and no torque limits: the torque is finite, but the
    // Coriolis terms overflow within the period, so the step fails as a whole.
    let p = PlantParams::fum_scara().without_torque_limits();
    let cfg = PositionControllerConfig {
        law: PositionLaw::Pd,
        ..Default::default()
    };
    let ctrl = PositionController::new(p, cfg).unwrap();
    let spin = PhaseState::new(rest().pos, Vector::<2>::new(1e150, -1e150));
    let coarse = SimTiming {
        solver: Solver::Ode1,
        ..Default::default()
    };
    let mut sim = RobotSim::new(p, ctrl, coarse, spin).unwrap();
    let before = sim;
    assert_eq!(
        sim.step(&JointCommand::hold(rest().pos)),
        Err(Error::NonFinite { what: "state" })
    );
    assert_eq!(sim, before);
}
