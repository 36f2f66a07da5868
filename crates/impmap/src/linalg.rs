//! The fixed-size linear-algebra types every module computes with: stack vectors and matrices
//! of `f64`, sized at compile time (`N` joints, `M` task coordinates). The lowest layer of the
//! crate: it imports nothing of it.

/// Column vector of `D` `f64`s on the stack.
pub type Vector<const D: usize> = nalgebra::SVector<f64, D>;
/// `R×C` matrix of `f64`s on the stack.
pub type Matrix<const R: usize, const C: usize> = nalgebra::SMatrix<f64, R, C>;
