//! `ForceInput::force_each` of force profiles — which shares the sine of a sin² pulse between
//! profiles whose pulse of the same index has the same window — equals each profile's own
//! `force`, bit for bit, at every time, inside, outside and on the edges of the windows, for
//! shared and distinct windows and for more pulses than it shares.

use impmap::force::{ForceInput, ForceProfile, ForceSegment, PulseShape, SHARED_WINDOWS};
use impmap::Vector;

fn seg(shape: PulseShape, start: f64, duration: f64, amplitude: f64, angle: f64) -> ForceSegment<2> {
    ForceSegment::new(
        shape,
        start,
        duration,
        amplitude,
        Vector::<2>::new(angle.cos(), angle.sin()),
    )
    .unwrap()
}

/// `force_each` against `force` on every profile at every time of `times`.
fn check<const N: usize>(profiles: &[ForceProfile<2>; N], times: &[f64]) -> usize {
    let refs: [&ForceProfile<2>; N] = std::array::from_fn(|i| &profiles[i]);
    let mut nonzero = 0;
    for &t in times {
        let got = ForceProfile::force_each(&refs, t);
        for (i, p) in profiles.iter().enumerate() {
            let want = p.force(t);
            for k in 0..2 {
                assert_eq!(
                    got[i][k].to_bits(),
                    want[k].to_bits(),
                    "profile {i} at t = {t}, axis {k}"
                );
            }
            nonzero += usize::from(want.norm() > 0.0);
        }
    }
    nonzero
}

fn times(end: f64, n: usize) -> Vec<f64> {
    let mut t: Vec<f64> = (0..=n)
        .map(|i| -0.1 + (end + 0.2) * i as f64 / n as f64)
        .collect();
    // Window edges and their neighbours.
    for e in [0.0f64, 0.5, 1.5, 2.0, 3.0, 3.5] {
        t.extend([
            e,
            f64::from_bits(e.to_bits().wrapping_sub(1)),
            e + 1e-12,
            e - 1e-12,
        ]);
    }
    t
}

/// Four profiles as a sweep makes them: one sin² window, different amplitudes and directions,
/// and a second pulse (shared by two of them, different in a third) overlapping the first.
#[test]
fn shared_windows_give_each_profiles_own_force() {
    let sin2 = PulseShape::Sin2;
    let profiles = [
        ForceProfile::new(vec![seg(sin2, 0.0, 3.0, 20.0, 0.0)]),
        ForceProfile::new(vec![seg(sin2, 0.0, 3.0, 7.5, 2.1), seg(sin2, 0.5, 1.5, 3.0, 1.0)]),
        ForceProfile::new(vec![
            seg(sin2, 0.0, 3.0, 40.0, -0.7),
            seg(sin2, 0.5, 1.5, 11.0, 4.0),
        ]),
        ForceProfile::new(vec![
            seg(sin2, 0.5, 1.0, 9.0, 0.3),
            seg(PulseShape::Trapezoid { rise: 0.2 }, 0.0, 2.0, 5.0, 1.2),
            seg(PulseShape::Ramp, 1.0, 2.0, 4.0, -2.0),
            seg(PulseShape::Constant, 2.0, 1.5, 1.0, 0.4),
        ]),
    ];
    let nonzero = check(&profiles, &times(3.5, 4001));
    assert!(nonzero > 4 * 3000, "{nonzero}");
    // One profile alone, and the same profile in every slot.
    check(&[profiles[1].clone()], &times(3.5, 501));
    check(
        &[profiles[2].clone(), profiles[2].clone(), profiles[2].clone()],
        &times(3.5, 501),
    );
}

/// More pulses than are shared: the ones beyond are evaluated per pulse.
#[test]
fn more_windows_than_shared_give_each_profiles_own_force() {
    let n = SHARED_WINDOWS + 3;
    let segments = |scale: f64| -> Vec<ForceSegment<2>> {
        (0..n)
            .map(|k| {
                seg(
                    PulseShape::Sin2,
                    0.05 * k as f64,
                    1.0 + 0.1 * k as f64,
                    scale * (1.0 + k as f64),
                    k as f64,
                )
            })
            .collect()
    };
    let profiles = [
        ForceProfile::new(segments(1.0)),
        ForceProfile::new(segments(2.5)),
        ForceProfile::new(segments(0.3)),
    ];
    let nonzero = check(&profiles, &times(2.5, 2001));
    assert!(nonzero > 3 * 1200, "{nonzero}");
}

/// Profiles whose pulses share shapes and windows, amplitude and direction aside (as a
/// sweep's cells do), with every shape, a zero and a negative amplitude: each profile's own
/// force.
#[test]
fn aligned_profiles_of_every_shape_give_each_profiles_own_force() {
    let shapes = [
        (PulseShape::Sin2, 0.0, 3.0),
        (PulseShape::Trapezoid { rise: 0.2 }, 0.5, 1.5),
        (PulseShape::Ramp, 1.0, 2.0),
        (PulseShape::Constant, 2.0, 1.5),
        (PulseShape::Sin2, 0.5, 1.0),
    ];
    let profile = |amp: f64, angle: f64| {
        ForceProfile::new(
            shapes
                .iter()
                .enumerate()
                .map(|(k, &(shape, start, duration))| {
                    seg(shape, start, duration, amp * (1.0 + k as f64), angle + k as f64)
                })
                .collect(),
        )
    };
    let profiles = [
        profile(20.0, 0.0),
        profile(0.0, 1.0),
        profile(-7.5, 2.1),
        profile(1e-3, -0.7),
    ];
    let nonzero = check(&profiles, &times(3.5, 4001));
    assert!(nonzero > 3 * 3500, "{nonzero}");
}
