//! The solver stage's singularity query (`SerialChain::singularity_clearance_with_gram`): it
//! must give the factor of `J Jᵀ` that `singularity_measure_above_with_gram` gives, bit for bit,
//! and may skip the measure's bound only where that measure lies above the floor. Checked on
//! the Panda and the UR5, 6-row and 3-row, over random poses, at and next to a singularity and
//! for Jacobians scaled down until the shortcut must not apply.

use super::common::{panda, ur5, ur5_q0};
use impmap::robot::{Chain, SerialChain};
use impmap::{Matrix, Vector};

/// A small deterministic generator (xorshift), uniform in `[-1, 1)`.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn bits<const R: usize, const C: usize>(m: &Option<Matrix<R, C>>) -> Option<Vec<u64>> {
    m.as_ref().map(|m| m.iter().map(|v| v.to_bits()).collect())
}

/// Compares the two queries on `j` at `floor`; returns whether the shortcut was taken.
fn check<R: SerialChain<N, M>, const N: usize, const M: usize>(
    robot: &R,
    j: &Matrix<M, N>,
    floor: f64,
) -> bool {
    let (measure, factor) = robot.singularity_measure_above_with_gram(j, floor);
    let (clearance, factor_c) = robot.singularity_clearance_with_gram(j, floor);
    assert_eq!(bits(&factor), bits(&factor_c), "factor differs at floor {floor}");
    if clearance.to_bits() == measure.to_bits() {
        return false;
    }
    assert!(
        measure > floor && clearance > floor,
        "clearance {clearance} for measure {measure} at floor {floor}"
    );
    true
}

fn sweep<const N: usize>(chain: &Chain<N>, q0: &Vector<N>, seed: u64) -> (usize, usize) {
    let mut rng = Rng(seed);
    let (mut taken, mut total) = (0, 0);
    for _ in 0..300 {
        let q = q0 + Vector::<N>::from_fn(|_, _| 1.5 * rng.next());
        let j6 = chain.jacobian6(&q);
        let j3 = j6.fixed_rows::<3>(0).into_owned();
        for floor in [0.0, 0.05, 0.5] {
            taken += usize::from(check::<_, N, 6>(chain, &j6, floor));
            taken += usize::from(check::<_, N, 3>(chain, &j3, floor));
            total += 2;
        }
    }
    (taken, total)
}

#[test]
fn the_factor_is_the_same_and_the_measure_is_skipped_only_above_the_floor() {
    let p = panda();
    let (taken, total) = sweep(
        &p,
        &Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]),
        7,
    );
    // The shortcut applies at floor 0 (a third of the queries) and nowhere else.
    assert!(taken > total / 4 && taken <= total / 3, "{taken} of {total}");
    let (taken, total) = sweep(&ur5(), &ur5_q0(), 11);
    assert!(taken > total / 4 && taken <= total / 3, "{taken} of {total}");
}

#[test]
fn near_a_singularity_the_measure_is_computed() {
    let c = ur5();
    let mut q = ur5_q0();
    // Wrist 2 at 0 aligns wrist 1 and wrist 3: the Gram matrix is singular.
    q[4] = 0.0;
    let j = c.jacobian6(&q);
    assert!(!check::<_, 6, 6>(&c, &j, 0.0));
    let (m, _) = SerialChain::<6, 6>::singularity_clearance_with_gram(&c, &j, 0.0);
    assert!(m < 1e-12, "{m:e}");
    // A Jacobian shrunk until the factor's pivots fall below 1e-10: the bound is formed.
    let j = c.jacobian6(&ur5_q0()) * 1e-11;
    assert!(!check::<_, 6, 6>(&c, &j, 0.0));
    // Non-finite entries: no shortcut either.
    let mut j = c.jacobian6(&ur5_q0());
    j[(2, 3)] = f64::NAN;
    assert!(!check::<_, 6, 6>(&c, &j, 0.0));
    let (m, _) = SerialChain::<6, 6>::singularity_clearance_with_gram(&c, &j, 0.0);
    assert!(m.is_nan(), "{m}");
}
