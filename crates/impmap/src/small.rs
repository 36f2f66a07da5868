//! Fixed-size kernels of the controller's hot path: the Cholesky factor of a small symmetric
//! positive definite matrix and triangular solves with it, written for sizes known at compile
//! time (the 6×6 Gram matrix `J Jᵀ` of a pose task, its 6×N right-hand sides), where nalgebra's
//! general routines spend most of their instructions on loop and view bookkeeping. Each
//! computes what the textbook algorithm computes, in the same order of operations as a plain
//! row-by-row loop; the tests compare them with nalgebra's.

// Index loops over rows and columns are the algorithms' own notation here.
#![allow(clippy::needless_range_loop)]

use crate::Matrix;

/// The lower Cholesky factor `L` of a symmetric positive definite `a` (`K×K`, only its lower
/// triangle is read), `a = L Lᵀ`, with zeros above the diagonal; `None` when a pivot is not
/// positive and finite (`a` is not positive definite).
#[inline(always)]
pub(crate) fn cholesky<const K: usize>(a: &Matrix<K, K>) -> Option<Matrix<K, K>> {
    // Column-major arrays (`x[c][r]`), so that every index is checked against a constant.
    let a = &a.data.0;
    let mut l = [[0.0f64; K]; K];
    for c in 0..K {
        let mut d = a[c][c];
        for lk in &l[..c] {
            d -= lk[c] * lk[c];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        l[c][c] = d;
        for r in c + 1..K {
            let mut v = a[c][r];
            for lk in &l[..c] {
                v -= lk[r] * lk[c];
            }
            l[c][r] = v / d;
        }
    }
    Some(Matrix::from_data(nalgebra::ArrayStorage(l)))
}

/// Solves `L X = B` in place (`B` is `K×C`) by forward substitution with the lower-triangular
/// `l` (`K×K`, only its lower triangle is read); `false` when a diagonal entry is zero.
#[inline(always)]
pub(crate) fn solve_lower<const K: usize, const C: usize>(l: &Matrix<K, K>, b: &mut Matrix<K, C>) -> bool {
    for r in 0..K {
        if l[(r, r)] == 0.0 {
            return false;
        }
    }
    for c in 0..C {
        for r in 0..K {
            let mut v = b[(r, c)];
            for k in 0..r {
                v -= l[(r, k)] * b[(k, c)];
            }
            b[(r, c)] = v / l[(r, r)];
        }
    }
    true
}

/// Solves `Lᵀ x = b` in place (`b` is `K×1`) by back substitution with the lower-triangular
/// `l`; `false` when a diagonal entry is zero.
#[inline(always)]
pub(crate) fn solve_lower_transposed<const K: usize>(l: &Matrix<K, K>, b: &mut Matrix<K, 1>) -> bool {
    for r in 0..K {
        if l[(r, r)] == 0.0 {
            return false;
        }
    }
    for r in (0..K).rev() {
        let mut v = b[r];
        for k in r + 1..K {
            v -= l[(k, r)] * b[k];
        }
        b[r] = v / l[(r, r)];
    }
    true
}

/// `a aᵀ` (`K×K`, exactly symmetric) of a `K×N` matrix, summed column by column of `a`.
#[inline(always)]
pub(crate) fn gram<const K: usize, const N: usize>(a: &Matrix<K, N>) -> Matrix<K, K> {
    let a = &a.data.0;
    let mut g = [[0.0f64; K]; K];
    // Every entry, both triangles: entry (r, c) and (c, r) are the same products summed in the
    // same order, so the result is exactly symmetric, and the inner loop runs over contiguous
    // columns, which the compiler vectorises.
    for col in a {
        for c in 0..K {
            let x = col[c];
            for r in 0..K {
                g[c][r] += col[r] * x;
            }
        }
    }
    Matrix::from_data(nalgebra::ArrayStorage(g))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Matrix<6, 7>, Matrix<6, 6>) {
        let a = Matrix::<6, 7>::from_fn(|r, c| {
            ((r * 7 + c) as f64 * 0.37).sin() + if r == c { 2.0 } else { 0.0 }
        });
        (a, a * a.transpose())
    }

    #[test]
    fn cholesky_is_nalgebra_s_factor() {
        let (_, g) = sample();
        let ours = cholesky(&g).unwrap();
        let theirs = g.cholesky().unwrap().unpack();
        assert!(
            (ours - theirs).norm() <= 1e-13 * theirs.norm(),
            "{ours} vs {theirs}"
        );
        assert!((ours * ours.transpose() - g).norm() <= 1e-13 * g.norm());
        for r in 0..6 {
            for c in r + 1..6 {
                assert_eq!(ours[(r, c)], 0.0);
            }
        }
    }

    #[test]
    fn cholesky_refuses_an_indefinite_matrix() {
        let mut g = sample().1;
        g[(3, 3)] = -1.0;
        assert!(cholesky(&g).is_none());
        assert!(cholesky(&Matrix::<3, 3>::from_element(f64::NAN)).is_none());
    }

    #[test]
    fn triangular_solves_invert_the_factor() {
        let (a, g) = sample();
        let l = cholesky(&g).unwrap();
        let mut y = a;
        assert!(solve_lower(&l, &mut y));
        assert!((l * y - a).norm() <= 1e-13 * a.norm());
        let b = Matrix::<6, 1>::from_fn(|r, _| r as f64 - 2.5);
        let mut x = b;
        assert!(solve_lower_transposed(&l, &mut x));
        assert!((l.transpose() * x - b).norm() <= 1e-13 * b.norm());
        let mut singular = l;
        singular[(2, 2)] = 0.0;
        assert!(!solve_lower(&singular, &mut y.clone()));
        assert!(!solve_lower_transposed(&singular, &mut x.clone()));
    }

    #[test]
    fn gram_is_a_times_its_transpose() {
        let (a, g) = sample();
        let ours = gram(&a);
        assert!((ours - g).norm() <= 1e-14 * g.norm());
        assert_eq!(ours, ours.transpose());
    }
}
