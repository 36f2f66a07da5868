//! Errors of the impedance laws and the comparison: singular equilibria, singular or
//! non-finite states, invalid parameters — each the typed error that names the problem.

use impmap::force::{ConstantForce, FnForce};
use impmap::integrate::{PhaseState, Solver};
use impmap::law::{JointLaw, DEFAULT_SINGULARITY_THRESHOLD};
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Error, Vector};

fn gains() -> CartesianGains<2> {
    CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).unwrap()
}

fn q0() -> Vector<2> {
    Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2)
}

#[test]
fn singular_equilibrium_is_rejected() {
    for method in Method::ALL {
        for q2 in [0.0, std::f64::consts::PI, 0.005] {
            let err = JointLaw::new(method, PlanarArm::fum_scara(), gains(), Vector::<2>::new(0.3, q2))
                .unwrap_err();
            let Error::Singular { measure, threshold } = err else {
                panic!("{err:?}")
            };
            assert!(
                measure <= threshold && threshold == DEFAULT_SINGULARITY_THRESHOLD,
                "{measure}"
            );
        }
        // Just outside the threshold is fine.
        assert!(JointLaw::new(
            method,
            PlanarArm::fum_scara(),
            gains(),
            Vector::<2>::new(0.3, 0.02)
        )
        .is_ok());
    }
    let cfg = ComparisonConfig {
        robot: PlanarArm::fum_scara(),
        gains: gains(),
        equilibrium: Vector::<2>::new(0.0, 0.0),
        methods: vec![Method::Ldmm],
        solver: Solver::Ode3,
        step: 1e-4,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: vec![],
    };
    let err = Comparison::new(cfg, ConstantForce(Vector::<2>::zeros())).unwrap_err();
    assert!(matches!(err, Error::Singular { .. }), "{err:?}");
}

#[test]
fn singular_and_non_finite_states_are_errors() {
    let law = JointLaw::new(Method::Smm, PlanarArm::fum_scara(), gains(), q0()).unwrap();
    let f = Vector::<2>::new(1.0, 2.0);
    assert!(matches!(
        law.acceleration(&Vector::<2>::new(0.4, 0.0), &Vector::zeros(), &f),
        Err(Error::Singular { .. })
    ));
    assert_eq!(
        law.acceleration(&q0(), &Vector::zeros(), &Vector::<2>::new(f64::NAN, 0.0)),
        Err(Error::NonFinite { what: "force" })
    );
    assert!(law
        .acceleration(&Vector::<2>::new(f64::NAN, 1.0), &Vector::zeros(), &f)
        .is_err());
    // Through a solver step, a force that turns non-finite mid-step is an error too.
    let force = FnForce(|t: f64| {
        if t > 0.0 {
            Vector::<2>::new(f64::INFINITY, 0.0)
        } else {
            Vector::zeros()
        }
    });
    let y = PhaseState::new(q0(), Vector::zeros());
    assert_eq!(
        Solver::Ode3.step(&law.driven_by(&force), 0.0, &y, 1e-3),
        Err(Error::NonFinite { what: "force" })
    );
}

#[test]
fn invalid_parameters_name_their_field() {
    let field = |r: Result<JointLaw<PlanarArm<2>, 2, 2>, Error>| match r {
        Err(Error::InvalidParameter { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let arm = PlanarArm::fum_scara();
    assert_eq!(
        field(JointLaw::with_threshold(Method::Cct, arm, gains(), q0(), -1.0)),
        "singularity_threshold"
    );
    assert_eq!(
        field(JointLaw::with_threshold(
            Method::Cct,
            arm,
            gains(),
            q0(),
            f64::NAN
        )),
        "singularity_threshold"
    );
    assert_eq!(
        field(JointLaw::new(
            Method::Cct,
            arm,
            gains(),
            Vector::<2>::new(f64::NAN, 1.0)
        )),
        "equilibrium"
    );
    // A redundant arm needs null-space gains, and the error says so; with them it is accepted.
    let arm3 = PlanarArm::new([0.3, 0.2, 0.1]).unwrap();
    match JointLaw::new(Method::Ldmm, arm3, gains(), Vector::<3>::new(0.1, 0.5, 0.5)) {
        Err(Error::InvalidParameter { field, reason }) => {
            assert_eq!(field, "nullspace");
            assert!(reason.contains("JᵀM_xJ is singular"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    let ns = impmap::law::nullspace::NullSpaceGains::<3>::scalar(0.1, 1.0, 2.0).unwrap();
    assert!(JointLaw::redundant(Method::Ldmm, arm3, gains(), ns, Vector::<3>::new(0.1, 0.5, 0.5)).is_ok());
    // Fewer joints than task coordinates is refused at the robot.
    let arm1 = PlanarArm::new([0.3]).unwrap();
    match JointLaw::new(Method::Smm, arm1, gains(), Vector::<1>::new(0.1)) {
        Err(Error::InvalidParameter { field, .. }) => assert_eq!(field, "robot"),
        other => panic!("{other:?}"),
    }
    for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let cfg = ComparisonConfig {
            robot: PlanarArm::fum_scara(),
            gains: gains(),
            equilibrium: q0(),
            methods: Method::ALL.to_vec(),
            solver: Solver::Ode3,
            step: bad,
            singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
            windows: vec![],
        };
        match Comparison::new(cfg, ConstantForce(Vector::<2>::zeros())) {
            Err(Error::InvalidParameter { field, .. }) => assert_eq!(field, "step"),
            other => panic!("step {bad}: {:?}", other.map(|_| ())),
        }
    }
    for (bad, path) in [
        ([0.4, 0.0], "link_lengths[1]"),
        ([-0.4, 0.3], "link_lengths[0]"),
        ([f64::NAN, 0.3], "link_lengths[0]"),
    ] {
        assert!(matches!(
            PlanarArm::new(bad),
            Err(Error::InvalidParameter { field, .. }) if field == path
        ));
    }
}
