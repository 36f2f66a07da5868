//! A URDF chain knows how far it can reach (`Chain::reach`): the bound is the URDF's own
//! segment lengths, no configuration exceeds it, and a pose comparison whose CIC reference is
//! pushed beyond it says when, so that the joint models' failures point at the reference.

use super::common::{panda, pose_gains, ur5, ur5_q0};
use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::robot::{Chain, SerialChain};
use impmap::sim::pose::{PoseComparison, PoseComparisonConfig};
use impmap::Vector;

/// A small deterministic generator (xorshift), so the samples are the same on every run.
fn uniform(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

fn sampled_max_distance<const N: usize>(c: &Chain<N>, samples: usize) -> f64 {
    let (o, r) = c.reach().expect("a revolute chain has a reach");
    let names = c.joint_names().to_vec();
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut max: f64 = 0.0;
    for _ in 0..samples {
        let q = Vector::<N>::from_fn(|i, _| {
            let l = c.joint_limits()[i];
            let (lo, hi) = (
                l.lower.max(-std::f64::consts::PI),
                l.upper.min(std::f64::consts::PI),
            );
            lo + (hi - lo) * uniform(&mut s)
        });
        let d = (c.pose(&q).position - o).norm();
        assert!(d <= r * (1.0 + 1e-12), "{names:?} at {q:?}: {d} > {r}");
        assert_ne!(
            SerialChain::<N, 3>::reachable(c, &c.pose(&q).position),
            Some(false)
        );
        max = max.max(d);
    }
    max / r
}

/// The UR5's reach is the sum of its URDF segment lengths from the shoulder-pan origin:
/// shoulder 0.13585, upper arm |(−0.1197, 0.425)|, forearm 0.39225, wrists 0.093, 0.09465 and
/// tool 0.0823 m.
#[test]
fn the_ur5s_reach_is_its_segment_lengths() {
    let c = ur5();
    let (o, r) = c.reach().unwrap();
    let expected =
        0.13585 + (0.1197f64.powi(2) + 0.425f64.powi(2)).sqrt() + 0.39225 + 0.093 + 0.09465 + 0.0823;
    assert!((r - expected).abs() < 1e-12, "{r} vs {expected}");
    assert!((o - Vector::<3>::new(0.0, 0.0, 0.089159)).norm() < 1e-12, "{o:?}");
}

/// No sampled configuration of the UR5 or the Panda lies beyond the bound, and some come
/// close to it (the bound is not vacuous).
#[test]
fn no_configuration_exceeds_the_reach() {
    let ur5 = sampled_max_distance(&ur5(), 20_000);
    let panda = sampled_max_distance(&panda(), 20_000);
    assert!(
        ur5 > 0.75 && panda > 0.75,
        "closest approach: UR5 {ur5}, Panda {panda}"
    );
}

/// Runs the UR5 under a 4 s push of `amplitude` [N] along x; returns the comparison and the
/// reference's distance from the shoulder at the step it was first reported out of reach.
fn push(amplitude: f64) -> (PoseComparison<Chain<6>, ForceProfile<6>, 6>, Option<f64>) {
    let force = ForceProfile::new(vec![ForceSegment::new(
        PulseShape::Sin2,
        0.0,
        4.0,
        amplitude,
        Vector::<6>::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    )
    .unwrap()]);
    let cfg = PoseComparisonConfig {
        robot: ur5(),
        gains: pose_gains(),
        equilibrium: ur5_q0(),
        methods: vec![Method::Smm, Method::Cct, Method::Ldmm],
        solver: Solver::Ode3,
        step: 1e-3,
        singularity_threshold: 1e-3,
        windows: vec![(0.0, 4.0)],
        nullspace: None,
    };
    let mut sim = PoseComparison::new(cfg, force).unwrap();
    let (o, _) = sim.robot().reach().unwrap();
    let mut at_leaving = None;
    while sim.time() < 4.0 - 1e-9 {
        sim.step();
        if at_leaving.is_none() && sim.cic_left_workspace().is_some() {
            at_leaving = Some((sim.cic_pose().position - o).norm());
        }
    }
    (sim, at_leaving)
}

/// A 1 kN push on 300 N/m stretches the reference 3.3 m, far beyond the UR5's 1.2 m: the
/// comparison records when it left, at the step its position first lay beyond the reach, and a
/// model's failure names the reference exactly when it came after.
#[test]
fn a_reference_pushed_out_of_reach_is_reported() {
    let (sim, at_leaving) = push(1000.0);
    let left = sim.cic_left_workspace().expect("the reference left the reach");
    assert!(left > 0.0 && left < 4.0, "{left}");
    assert!(
        (left - sim.time()).abs() > 0.1,
        "reported at the step it happened, not at the end"
    );
    let (_, r) = sim.robot().reach().unwrap();
    let d = at_leaving.unwrap();
    assert!(
        d > r && d < r * 1.01,
        "reported at {d} m from the shoulder, reach {r} m"
    );
    // A model that failed after the reference left is told so; one that failed before (the
    // stretched elbow is singular before the bound, which is only necessary) keeps its reason.
    assert!(sim.lanes().iter().any(|l| l.failure().is_some()));
    for lane in sim.lanes() {
        if let Some(f) = lane.failure() {
            let blames = f
                .reason(sim.cic_left_workspace())
                .contains("left the robot's reachable workspace");
            assert_eq!(blames, f.time >= left - 1e-9, "{}: {f:?}", lane.method());
        }
    }
    // A push within reach leaves nothing to report.
    assert!(push(30.0).0.cic_left_workspace().is_none());
}
