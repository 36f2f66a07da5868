//! The generic plant (`plant::ChainPlant`) on the Panda: computed-torque position control with
//! gravity compensation tracks a smooth joint reference, its error falls as the gains rise,
//! torques clamp at the effort limits and the clamped periods are counted, it holds still
//! against gravity, and a control step allocates nothing.

use super::common::panda;
use crate::common::counting::allocations_in;
use impmap::plant::{ChainCommand, ChainDrive, ChainPlant, ChainPlantConfig};
use impmap::{Error, Vector};

fn q0() -> Vector<7> {
    Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8])
}

/// `θ_ref(t) = θ₀ + a (1 − cos ω t)` per joint, with its rates: it starts at rest at `θ₀`.
fn reference(t: f64) -> ChainCommand<7> {
    let a = Vector::<7>::from_column_slice(&[0.3, 0.2, -0.25, 0.3, 0.4, -0.3, 0.5]);
    let w = 2.0;
    ChainCommand {
        pos: q0() + a * (1.0 - (w * t).cos()),
        vel: a * (w * (w * t).sin()),
        acc: a * (w * w * (w * t).cos()),
    }
}

fn drives() -> [ChainDrive; 7] {
    [ChainDrive {
        armature: 0.1,
        viscous: 0.5,
        coulomb: 0.3,
    }; 7]
}

fn max_tracking_error(omega_n: f64) -> (f64, u64) {
    let c = panda();
    let cfg = ChainPlantConfig {
        drives: drives(),
        omega_n,
        ..ChainPlantConfig::ideal_drives()
    };
    let mut plant = ChainPlant::new(&c, cfg, q0()).unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        plant.step(&reference(plant.time())).unwrap();
        worst = worst.max((plant.state().pos - reference(plant.time()).pos).amax());
    }
    (worst, plant.saturated_periods())
}

#[test]
fn tracks_a_smooth_reference_and_tighter_with_higher_gains() {
    let (e50, sat) = max_tracking_error(50.0);
    let (e100, _) = max_tracking_error(100.0);
    assert_eq!(sat, 0, "the Panda's own effort limits suffice here");
    assert!(e50 < 2e-3, "tracking error {e50:e} rad");
    assert!(
        e100 < e50 / 1.5,
        "doubling ω_n must shrink the error: {e50:e} → {e100:e}"
    );
}

#[test]
fn holds_still_against_gravity_and_clamps_at_low_effort_limits() {
    let c = panda();
    let mut plant = ChainPlant::new(&c, ChainPlantConfig::ideal_drives(), q0()).unwrap();
    let hold = ChainCommand {
        pos: q0(),
        vel: Vector::zeros(),
        acc: Vector::zeros(),
    };
    for _ in 0..500 {
        plant.step(&hold).unwrap();
    }
    assert!(
        (plant.state().pos - q0()).amax() < 1e-9,
        "gravity compensation holds the pose"
    );
    // With 5 N·m everywhere the shoulder cannot hold the arm: clamped every period, and it sags.
    let weak = ChainPlantConfig {
        effort_limits: Some([5.0; 7]),
        ..ChainPlantConfig::ideal_drives()
    };
    let mut plant = ChainPlant::new(&c, weak, q0()).unwrap();
    for _ in 0..200 {
        let tau = plant.step(&hold).unwrap();
        assert!(tau.amax() <= 5.0);
    }
    assert_eq!(plant.saturated_periods(), 200);
    assert!((plant.state().pos - q0()).amax() > 1e-2);
}

#[test]
fn bad_configurations_name_their_field_and_a_step_allocates_nothing() {
    let c = panda();
    let mut d = drives();
    d[2].viscous = -1.0;
    let e = ChainPlant::new(
        &c,
        ChainPlantConfig {
            drives: d,
            ..ChainPlantConfig::ideal_drives()
        },
        q0(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidParameter { field, .. } if field == "drives[2].viscous"
        ),
        "{e}"
    );
    let e = ChainPlant::new(
        &c,
        ChainPlantConfig {
            effort_limits: Some([0.0; 7]),
            ..ChainPlantConfig::ideal_drives()
        },
        q0(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidParameter { field, .. } if field == "effort_limits[0]"
        ),
        "{e}"
    );
    let mut plant = ChainPlant::new(
        &c,
        ChainPlantConfig {
            drives: drives(),
            ..ChainPlantConfig::ideal_drives()
        },
        q0(),
    )
    .unwrap();
    let cmd = reference(0.01);
    let n = allocations_in(|| {
        for _ in 0..50 {
            plant.step(&cmd).unwrap();
        }
    });
    assert_eq!(n, 0);
    let nan = ChainCommand {
        pos: Vector::from_element(f64::NAN),
        ..cmd
    };
    assert!(matches!(
        plant.step(&nan),
        Err(Error::NonFinite { what: "command" })
    ));
}
