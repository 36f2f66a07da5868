//! SMM and CCT agree with CIC only to first order in the displacement (spec §3): with no force
//! they stay exactly at equilibrium, and for small forces their error against CIC grows as the
//! square of the force amplitude, so error / displacement vanishes as the amplitude does.

use crate::common;

use impmap::force::ConstantForce;
use impmap::mapping::Method;
use impmap::Vector;

const SMALL: [Method; 2] = [Method::Smm, Method::Cct];

/// Max error of SMM and CCT against CIC, and the CIC peak displacement, under the canonical
/// profile scaled to amplitude `a` [N].
fn errors(a: f64) -> ([f64; 2], f64) {
    let sim = common::run_paper(SMALL.to_vec(), common::scaled_canonical(a));
    let mut e = [0.0; 2];
    for (k, lane) in sim.lanes().iter().enumerate() {
        assert!(lane.failure().is_none());
        e[k] = lane.stats().max_error_norm;
    }
    (e, sim.cic_peak_displacement())
}

#[test]
fn zero_force_gives_zero_error() {
    let sim = common::run_paper(Method::ALL.to_vec(), ConstantForce(Vector::<2>::zeros()));
    assert_eq!(sim.cic_peak_displacement(), 0.0);
    for lane in sim.lanes() {
        let s = lane.stats();
        assert!(
            s.max_error_norm < 1e-15,
            "{}: {:e}",
            lane.method(),
            s.max_error_norm
        );
        assert!((lane.state().pos - common::paper_equilibrium()).amax() < 1e-15);
        assert!(lane.state().vel.amax() < 1e-15);
    }
    // Zero-amplitude pulses are zero force as well.
    let (e, peak) = errors(0.0);
    assert_eq!(peak, 0.0);
    assert!(e.iter().all(|&v| v < 1e-15), "{e:?}");
}

#[test]
fn error_grows_as_the_square_of_the_amplitude() {
    let (e_half, d_half) = errors(0.5);
    let (e_one, d_one) = errors(1.0);
    // CIC is linear: its displacement doubles exactly (to roundoff) with the force.
    assert!((d_one / d_half - 2.0).abs() < 1e-9, "{d_one} / {d_half}");
    for (k, m) in SMALL.iter().enumerate() {
        let slope = (e_one[k] / e_half[k]).ln() / 2f64.ln();
        assert!(
            (slope - 2.0).abs() < 0.05,
            "{m}: log–log slope {slope} (errors {:e}, {:e})",
            e_half[k],
            e_one[k]
        );
    }
}

#[test]
fn relative_error_vanishes_in_the_small_displacement_limit() {
    let mut prev = [f64::INFINITY; 2];
    for a in [2.0, 0.2, 0.02] {
        let (e, d) = errors(a);
        assert!(d > 0.0);
        for k in 0..2 {
            let rel = e[k] / d;
            // First order: the relative error shrinks in proportion to the amplitude.
            assert!(
                rel < 0.2 * prev[k],
                "{}: error/displacement {rel:e} at {a} N (previous {:e})",
                SMALL[k],
                prev[k]
            );
            prev[k] = rel;
        }
    }
    assert!(prev.iter().all(|&r| r < 1e-3), "{prev:?}");
}
