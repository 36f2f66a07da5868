//! Invalid controller configurations are typed errors naming the offending field.

use impmap::control::{Controller, ControllerConfig, IkError, InverseKinematics, Limits, Mode, SensorConfig};
use impmap::mapping::Method;
use impmap::robot::{PlanarArm, SerialChain};
use impmap::{CartesianGains, Error, Matrix, Vector};
use std::f64::consts::FRAC_PI_2;

type Cfg = ControllerConfig<PlanarArm<2>, 2, 2>;
type IkFn = fn(&PlanarArm<2>, &Vector<2>, &Vector<2>) -> Result<Vector<2>, IkError>;

fn base(mode: Mode) -> Cfg {
    let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
    ControllerConfig::new(
        PlanarArm::fum_scara(),
        mode,
        gains,
        Vector::<2>::new(0.0, FRAC_PI_2),
    )
}

fn field_of<R>(cfg: ControllerConfig<R, 2, 2>) -> impmap::FieldPath
where
    R: SerialChain<2, 2, Pose = Vector<2>> + InverseKinematics<2, 2> + Clone,
{
    let ik = cfg.robot.clone();
    match Controller::with_inverse_kinematics(cfg, ik) {
        Err(Error::InvalidParameter { field, .. }) => field,
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("accepted an invalid configuration"),
    }
}

#[test]
fn the_largest_valid_substeps_is_accepted() {
    let mut c = base(Mode::Joint(Method::Ldmm));
    c.substeps = impmap::control::MAX_SUBSTEPS;
    assert!(Controller::new(c).is_ok());
}

#[test]
fn each_invalid_field_is_named() {
    let modify = |f: &dyn Fn(&mut Cfg)| {
        let mut c = base(Mode::Joint(Method::Ldmm));
        f(&mut c);
        field_of(c)
    };
    assert_eq!(modify(&|c| c.substeps = 0), "substeps");
    // The CLI's limit is the library's: 1e8 sub-steps made one "1 kHz" update take 11 s.
    assert_eq!(modify(&|c| c.substeps = 100_000_000), "substeps");
    assert_eq!(
        modify(&|c| c.substeps = impmap::control::MAX_SUBSTEPS + 1),
        "substeps"
    );
    assert_eq!(
        modify(&|c| c.singularity_threshold = 1.0),
        "singularity_threshold"
    );
    assert_eq!(
        modify(&|c| c.singularity_threshold = -1e-3),
        "singularity_threshold"
    );
    assert_eq!(
        modify(&|c| c.singularity_threshold = f64::NAN),
        "singularity_threshold"
    );
    assert_eq!(
        modify(&|c| c.singularity_warning = c.singularity_threshold),
        "singularity_warning"
    );
    assert_eq!(
        modify(&|c| c.singularity_warning = f64::INFINITY),
        "singularity_warning"
    );
    assert_eq!(modify(&|c| c.gain_time_constant = -0.1), "gain_time_constant");
    assert_eq!(modify(&|c| c.max_dt = 0.0), "max_dt");
    assert_eq!(modify(&|c| c.equilibrium[0] = f64::NAN), "equilibrium");
    assert_eq!(
        modify(&|c| c.limits = Limits {
            max_velocity: Some(Vector::<2>::new(1.0, 0.0)),
            ..Limits::default()
        }),
        "limits.max_velocity[1]"
    );
    assert_eq!(
        modify(&|c| c.limits.max_acceleration = Some(Vector::<2>::new(f64::NAN, 1.0))),
        "limits.max_acceleration[0]"
    );
    assert_eq!(modify(&|c| c.sensor.cutoff_hz = Some(-5.0)), "sensor.cutoff_hz");
    assert_eq!(
        modify(&|c| c.sensor.rotation = Some(Matrix::<2, 2>::new(2.0, 0.0, 0.0, 0.5))),
        "sensor.rotation"
    );
    assert_eq!(
        modify(&|c| c.sensor = SensorConfig::default().with_only_axis(5)),
        "sensor.keep_axes"
    );
    // The defaults are valid.
    assert!(Controller::new(base(Mode::Joint(Method::Ldmm))).is_ok());
    assert!(Controller::with_inverse_kinematics(base(Mode::Cic), PlanarArm::fum_scara()).is_ok());
    // CIC is the one mode that needs inverse kinematics: without it, it is refused.
    assert!(matches!(
        Controller::new(base(Mode::Cic)),
        Err(Error::InvalidParameter { field, .. }) if field == "mode"
    ));
}

#[test]
fn a_singular_equilibrium_is_refused() {
    let mut c = base(Mode::Joint(Method::Smm));
    c.equilibrium = Vector::<2>::new(0.3, 0.0);
    assert!(matches!(Controller::new(c), Err(Error::Singular { .. })));
    let mut c = base(Mode::Cic);
    let ik = c.robot;
    c.equilibrium = Vector::<2>::new(0.3, 1e-3);
    assert!(matches!(
        Controller::with_inverse_kinematics(c, ik),
        Err(Error::Singular { .. })
    ));
}

#[test]
fn a_redundant_arm_needs_nullspace_gains_in_a_joint_mode() {
    let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
    let arm = PlanarArm::new([0.3, 0.3, 0.2]).unwrap();
    let mut cfg = ControllerConfig::new(
        arm,
        Mode::Joint(Method::Ldmm),
        gains,
        Vector::<3>::new(0.0, 1.0, 1.0),
    );
    match Controller::new(cfg.clone()) {
        Err(Error::InvalidParameter { field, reason }) if field == "nullspace" => {
            assert!(reason.contains("null-space gains"), "{reason}");
        }
        other => panic!("expected a nullspace error, got {other:?}"),
    }
    cfg.nullspace = Some(impmap::law::nullspace::NullSpaceGains::scalar(0.1, 1.0, 2.0).unwrap());
    assert!(Controller::new(cfg).is_ok());
}

/// The FUM SCARA kinematics, with or without a (possibly wrong) inverse kinematics.
#[derive(Clone)]
struct Wrapped {
    arm: PlanarArm<2>,
    ik: Option<IkFn>,
}

impl SerialChain<2, 2> for Wrapped {
    type Pose = Vector<2>;

    fn forward_kinematics(&self, q: &Vector<2>) -> Vector<2> {
        self.arm.forward_kinematics(q)
    }
    fn jacobian_into(&self, q: &Vector<2>, j: &mut Matrix<2, 2>) {
        self.arm.jacobian_into(q, j)
    }
    fn hessian_into(&self, q: &Vector<2>, h: &mut [Matrix<2, 2>; 2]) {
        self.arm.hessian_into(q, h)
    }
    fn manipulability_scale(&self) -> f64 {
        self.arm.manipulability_scale()
    }
}

impl InverseKinematics<2, 2> for Wrapped {
    fn inverse_kinematics(&self, x: &Vector<2>, reference: &Vector<2>) -> Result<Vector<2>, IkError> {
        match self.ik {
            Some(ik) => ik(&self.arm, x, reference),
            None => Err(IkError::Unsupported),
        }
    }
}

#[test]
fn cic_mode_needs_a_working_inverse_kinematics() {
    let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
    let q0 = Vector::<2>::new(0.0, FRAC_PI_2);
    let cfg = |ik| {
        ControllerConfig::new(
            Wrapped {
                arm: PlanarArm::fum_scara(),
                ik,
            },
            Mode::Cic,
            gains,
            q0,
        )
    };
    assert_eq!(field_of(cfg(None)), "mode");
    // An IK that answers the other elbow branch does not reproduce the equilibrium.
    let wrong_branch: IkFn = |arm, x, _| arm.inverse_kinematics_elbow(x, impmap::control::Elbow::Negative);
    assert_eq!(field_of(cfg(Some(wrong_branch))), "mode");
    let right: IkFn = |arm, x, r| arm.inverse_kinematics(x, r);
    let ik = |ik| Wrapped {
        arm: PlanarArm::fum_scara(),
        ik,
    };
    assert!(Controller::with_inverse_kinematics(cfg(Some(right)), ik(Some(right))).is_ok());
    // Joint modes do not need inverse kinematics at all.
    let joint = ControllerConfig::new(
        Wrapped {
            arm: PlanarArm::fum_scara(),
            ik: None,
        },
        Mode::Joint(Method::Ldmm),
        gains,
        q0,
    );
    assert!(Controller::new(joint).is_ok());
}
