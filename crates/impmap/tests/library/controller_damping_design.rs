//! `damping_from_ratio`: per-axis `2ζ√(mk)` for diagonal gains, and for full matrices every
//! closed-loop mode of `M Ẍ + D Ẋ + K X = 0` has damping ratio ζ (checked on the eigenvalues
//! of the first-order state matrix, an independent computation).

use impmap::control::damping_from_ratio;
use impmap::{Error, Matrix, Vector};
use nalgebra::DMatrix;

/// Eigenvalues of `[[0, I], [−M⁻¹K, −M⁻¹D]]`.
fn modes<const M: usize>(
    m: &Matrix<M, M>,
    d: &Matrix<M, M>,
    k: &Matrix<M, M>,
) -> Vec<nalgebra::Complex<f64>> {
    let minv = m.try_inverse().unwrap();
    let mut a = DMatrix::<f64>::zeros(2 * M, 2 * M);
    for i in 0..M {
        a[(i, M + i)] = 1.0;
        for j in 0..M {
            a[(M + i, j)] = -(minv * k)[(i, j)];
            a[(M + i, M + j)] = -(minv * d)[(i, j)];
        }
    }
    a.complex_eigenvalues().iter().copied().collect()
}

fn ratios<const M: usize>(m: &Matrix<M, M>, d: &Matrix<M, M>, k: &Matrix<M, M>) -> Vec<f64> {
    modes(m, d, k).iter().map(|s| -s.re / s.norm()).collect()
}

#[test]
fn diagonal_gains_give_the_per_axis_formula() {
    let m = Matrix::<3, 3>::from_diagonal(&Vector::<3>::new(25.0, 2.0, 7.5));
    let k = Matrix::<3, 3>::from_diagonal(&Vector::<3>::new(50.0, 800.0, 0.0));
    for zeta in [0.0, 0.3, 1.0, 2.5] {
        let d = damping_from_ratio(&m, &k, zeta).unwrap();
        let expected = Matrix::<3, 3>::from_diagonal(&Vector::<3>::from_fn(|i, _| {
            2.0 * zeta * (m[(i, i)] * k[(i, i)]).sqrt()
        }));
        assert!(
            (d - expected).amax() < 1e-10 * expected.amax().max(1.0),
            "ζ = {zeta}: {d}"
        );
    }
}

#[test]
fn full_gains_give_every_mode_the_damping_ratio() {
    let m = Matrix::<2, 2>::new(3.0, 1.2, 1.2, 2.0);
    let k = Matrix::<2, 2>::new(50.0, -12.0, -12.0, 30.0);
    for zeta in [0.05, 0.3, 0.7, 0.95] {
        let d = damping_from_ratio(&m, &k, zeta).unwrap();
        assert!((d - d.transpose()).amax() < 1e-12);
        for r in ratios(&m, &d, &k) {
            assert!((r - zeta).abs() < 1e-9, "ζ = {zeta}: mode ratio {r}");
        }
        // Per-axis design is wrong for coupled gains: some mode misses ζ.
        let naive = Matrix::<2, 2>::from_diagonal(&Vector::<2>::from_fn(|i, _| {
            2.0 * zeta * (m[(i, i)] * k[(i, i)]).sqrt()
        }));
        let worst = ratios(&m, &naive, &k)
            .iter()
            .map(|r| (r - zeta).abs())
            .fold(0.0, f64::max);
        assert!(
            worst > 1e-2,
            "ζ = {zeta}: the naive design happens to work ({worst})"
        );
    }
}

#[test]
fn full_three_dimensional_gains() {
    let a = Matrix::<3, 3>::new(1.0, 0.4, -0.2, 0.0, 1.5, 0.3, 0.1, -0.5, 0.8);
    let m = a * a.transpose() + Matrix::<3, 3>::identity() * 0.5;
    let b = Matrix::<3, 3>::new(4.0, 1.0, 0.0, -2.0, 3.0, 1.0, 0.5, 0.5, 6.0);
    let k = b * b.transpose();
    let zeta = 0.4;
    let d = damping_from_ratio(&m, &k, zeta).unwrap();
    let rs = ratios(&m, &d, &k);
    assert_eq!(rs.len(), 6);
    for r in rs {
        assert!((r - zeta).abs() < 1e-9, "mode ratio {r}");
    }
}

#[test]
fn critical_and_overdamped_modes_have_the_designed_real_poles() {
    // For ζ ≥ 1 each mode has real poles ω(−ζ ± √(ζ² − 1)), with ω² the generalized
    // eigenvalues of (K, M): the product of each pole pair is ω², their sum −2ζω.
    let m = Matrix::<2, 2>::new(3.0, 1.2, 1.2, 2.0);
    let k = Matrix::<2, 2>::new(50.0, -12.0, -12.0, 30.0);
    let zeta = 1.8;
    let d = damping_from_ratio(&m, &k, zeta).unwrap();
    // ω² from det(K − λM) = 0.
    let (a2, a1, a0) = (
        m.determinant(),
        -(k[(0, 0)] * m[(1, 1)] + k[(1, 1)] * m[(0, 0)] - 2.0 * k[(0, 1)] * m[(0, 1)]),
        k.determinant(),
    );
    let disc = (a1 * a1 - 4.0 * a2 * a0).sqrt();
    let mut expected: Vec<f64> = [(-a1 - disc) / (2.0 * a2), (-a1 + disc) / (2.0 * a2)]
        .iter()
        .flat_map(|&l: &f64| {
            let w = l.sqrt();
            let r = (zeta * zeta - 1.0).sqrt();
            [w * (-zeta - r), w * (-zeta + r)]
        })
        .collect();
    let mut got: Vec<f64> = modes(&m, &d, &k)
        .iter()
        .map(|s| {
            assert!(s.im.abs() < 1e-9);
            s.re
        })
        .collect();
    expected.sort_by(f64::total_cmp);
    got.sort_by(f64::total_cmp);
    for (g, e) in got.iter().zip(&expected) {
        assert!((g - e).abs() < 1e-8 * e.abs(), "{got:?} vs {expected:?}");
    }
}

#[test]
fn invalid_inputs_are_typed_errors() {
    let m = Matrix::<2, 2>::identity();
    let k = Matrix::<2, 2>::identity() * 10.0;
    let not_pd = Matrix::<2, 2>::new(1.0, 2.0, 2.0, 1.0);
    assert!(matches!(
        damping_from_ratio(&not_pd, &k, 0.7),
        Err(Error::InvalidGain { field, .. }) if field == "mass"
    ));
    let indefinite = Matrix::<2, 2>::new(1.0, 0.0, 0.0, -1.0);
    assert!(matches!(
        damping_from_ratio(&m, &indefinite, 0.7),
        Err(Error::InvalidGain { field, .. }) if field == "stiffness"
    ));
    for zeta in [-0.1, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            damping_from_ratio(&m, &k, zeta),
            Err(Error::InvalidParameter { field, .. }) if field == "zeta"
        ));
    }
}
