//! Cartesian gain validation: each bad matrix is rejected with `Error::InvalidGain` naming the
//! field and the problem; valid full and semi-definite gains are accepted.

use impmap::{CartesianGains, CartesianImpedance, Error, GainProblem, Matrix};

fn paper() -> CartesianImpedance<2> {
    CartesianImpedance::diagonal([10.0; 2], [100.0; 2], [100.0; 2])
}

fn problem(imp: CartesianImpedance<2>) -> (impmap::FieldPath, GainProblem) {
    match CartesianGains::new(imp) {
        Err(Error::InvalidGain { field, problem }) => (field, problem),
        other => panic!("expected InvalidGain, got {other:?}"),
    }
}

#[test]
fn valid_gains_are_accepted() {
    let g = CartesianGains::new(paper()).unwrap();
    assert!((g.mass_inverse() * g.mass() - Matrix::<2, 2>::identity()).amax() < 1e-15);
    // Full SPD matrices, and zero (semi-definite) damping and stiffness.
    let full = CartesianImpedance {
        mass: Matrix::<2, 2>::new(4.0, 1.0, 1.0, 3.0),
        damping: Matrix::zeros(),
        stiffness: Matrix::<2, 2>::new(1.0, 1.0, 1.0, 1.0),
    };
    let g = CartesianGains::new(full).unwrap();
    assert!((g.mass_inverse() * full.mass - Matrix::<2, 2>::identity()).amax() < 1e-15);
}

#[test]
fn non_symmetric_matrices_are_rejected() {
    for field in ["mass", "damping", "stiffness"] {
        let mut imp = paper();
        let m = match field {
            "mass" => &mut imp.mass,
            "damping" => &mut imp.damping,
            _ => &mut imp.stiffness,
        };
        m[(0, 1)] = 1.0;
        let (f, p) = problem(imp);
        assert_eq!(f, field);
        assert_eq!(p, GainProblem::NotSymmetric { asymmetry: 1.0 });
    }
}

#[test]
fn mass_must_be_positive_definite() {
    for mass in [
        Matrix::<2, 2>::new(1.0, 0.0, 0.0, 0.0),
        Matrix::<2, 2>::new(1.0, 0.0, 0.0, -2.0),
        Matrix::<2, 2>::new(1.0, 2.0, 2.0, 1.0),
    ] {
        let (f, p) = problem(CartesianImpedance { mass, ..paper() });
        assert_eq!(f, "mass");
        let GainProblem::NotPositiveDefinite { min_eigenvalue } = p else {
            panic!("{p:?}")
        };
        // Eigenvalues: 0, −2 and −1 (for [[1, 2], [2, 1]]).
        assert!(min_eigenvalue <= 1e-15, "{min_eigenvalue}");
    }
}

#[test]
fn damping_and_stiffness_must_not_be_indefinite() {
    let indefinite = Matrix::<2, 2>::new(1.0, 2.0, 2.0, 1.0);
    let (f, p) = problem(CartesianImpedance {
        damping: indefinite,
        ..paper()
    });
    assert_eq!(f, "damping");
    let GainProblem::Indefinite { min_eigenvalue } = p else {
        panic!("{p:?}")
    };
    assert!((min_eigenvalue + 1.0).abs() < 1e-12);
    let (f, p) = problem(CartesianImpedance {
        stiffness: Matrix::from_diagonal(&[100.0, -1.0].into()),
        ..paper()
    });
    assert_eq!(f, "stiffness");
    let GainProblem::Indefinite { min_eigenvalue } = p else {
        panic!("{p:?}")
    };
    assert!((min_eigenvalue + 1.0).abs() < 1e-12);
}

#[test]
fn non_finite_elements_are_rejected() {
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut imp = paper();
        imp.stiffness[(1, 1)] = v;
        let (f, p) = problem(imp);
        assert_eq!((f, p), ("stiffness[1][1]".into(), GainProblem::NonFinite));
        // The path names the element by row, then column.
        let mut imp = paper();
        imp.mass[(1, 0)] = v;
        let (f, p) = problem(imp);
        assert_eq!((f, p), ("mass[1][0]".into(), GainProblem::NonFinite));
        assert_eq!(f.without_indices(), "mass");
    }
    let err = CartesianGains::diagonal([10.0, f64::NAN], [1.0; 2], [1.0; 2]).unwrap_err();
    assert!(err.to_string().contains("mass"), "{err}");
}
