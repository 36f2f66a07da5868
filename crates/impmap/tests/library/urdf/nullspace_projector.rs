//! The null-space projector of a redundant arm (spec §9) on the 7-joint Panda: `J P = 0`,
//! `P² = P`, `P` symmetric, `J⁺ᵀ Pᵀ = 0` (why LDMM's task motion stays CIC), rank `n − m`;
//! the damping is zero outside its band and shrinks `J P` only to `O(λ²)` inside; and the
//! gains are validated like the Cartesian ones, naming the field.

use super::common::panda;
use impmap::law::nullspace::{damping_for, projector, NullSpaceGains};
use impmap::{Error, Matrix, Vector};

fn panda_j() -> Matrix<6, 7> {
    let c = panda();
    c.jacobian6(&Vector::<7>::from_column_slice(&[
        0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8,
    ]))
}

#[test]
fn the_exact_projector_annihilates_the_task() {
    let j = panda_j();
    let p = projector(&j, 0.0).unwrap();
    assert!((j * p).amax() < 1e-13);
    assert!((p * p - p).amax() < 1e-13);
    assert!((p - p.transpose()).amax() < 1e-13);
    assert!(
        (p.trace() - 1.0).abs() < 1e-12,
        "rank n − m = 1: trace {}",
        p.trace()
    );
    let jplus = j.transpose() * (j * j.transpose()).try_inverse().unwrap();
    assert!((jplus.transpose() * p.transpose()).amax() < 1e-12);
}

#[test]
fn damping_only_inside_its_band_and_only_to_second_order() {
    assert_eq!(damping_for(0.5, 0.1, 1e-2), 0.0);
    assert_eq!(damping_for(0.1, 0.1, 1e-2), 0.0);
    assert!((damping_for(0.0, 0.1, 1e-2) - 1e-2).abs() < 1e-18);
    assert!((damping_for(0.05, 0.1, 1e-2) - 0.75e-2).abs() < 1e-15);
    assert_eq!(damping_for(f64::NAN, 0.1, 1e-2), 0.0);
    let j = panda_j();
    let e1 = (j * projector(&j, 1e-4).unwrap()).amax();
    let e2 = (j * projector(&j, 2e-4).unwrap()).amax();
    assert!(e1 > 1e-8, "{e1:e}");
    assert!(((e2 / e1).log2() - 1.0).abs() < 0.05, "J P ∝ λ²: {e1:e} {e2:e}");
}

#[test]
fn null_space_gains_are_validated_by_name() {
    assert!(NullSpaceGains::<7>::scalar(1.0, 2.0, 3.0).is_ok());
    let e = NullSpaceGains::<7>::scalar(0.0, 2.0, 3.0).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidGain { field, .. } if field == "nullspace.mass"
        ),
        "{e}"
    );
    let mut d = Matrix::<3, 3>::identity();
    d[(0, 1)] = 0.5;
    let e = NullSpaceGains::<3>::new(Matrix::identity(), d, Matrix::identity()).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidGain { field, .. } if field == "nullspace.damping"
        ),
        "{e}"
    );
    let e = NullSpaceGains::<3>::diagonal([1.0; 3], [1.0; 3], [1.0, -1.0, 1.0]).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidGain { field, .. } if field == "nullspace.stiffness"
        ),
        "{e}"
    );
}
