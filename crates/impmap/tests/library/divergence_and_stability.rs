//! A step beyond the solver's stability limit: the limit is computed exactly from each
//! solver's own stability function (Euler's 2/|λ| on the real axis, RK4's 2√2/ω on the
//! imaginary axis, none for Euler on an undamped mode), and a comparison run past it stops
//! its diverging reference and joint model with `Error::Diverged` instead of reporting 1e46 m
//! as a result (the FUM SCARA with K = 1e5 N/m, ode4, h = 0.05 s).

use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::stability::{amplification, check, impedance_modes};
use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Error, Vector};

fn gains(m: f64, d: f64, k: f64) -> CartesianGains<2> {
    CartesianGains::diagonal([m; 2], [d; 2], [k; 2]).unwrap()
}

#[test]
fn stability_functions_are_the_solvers_own() {
    // R(z) = Σ zᵏ/k! up to the order for ode1–ode4 (their stage counts equal their orders).
    let z = (-0.3, 0.7);
    for (solver, p) in [
        (Solver::Ode1, 1),
        (Solver::Ode2, 2),
        (Solver::Ode3, 3),
        (Solver::Ode4, 4),
    ] {
        let (mut re, mut im, mut tr, mut ti) = (0.0, 0.0, 1.0, 0.0);
        for k in 0..=p {
            if k > 0 {
                let (a, b) = (tr * z.0 - ti * z.1, tr * z.1 + ti * z.0);
                (tr, ti) = (a / k as f64, b / k as f64);
            }
            re += tr;
            im += ti;
        }
        let r = amplification(solver, z);
        assert!(
            (r - re.hypot(im)).abs() < 1e-14,
            "{solver}: {r} vs {}",
            re.hypot(im)
        );
    }
}

#[test]
fn step_limits_match_the_closed_forms() {
    // A purely damped mode: M = 1, D = 10, K = 0 → λ = 0 and λ = −10; Euler's limit 2/10.
    let damped = gains(1.0, 10.0, 0.0);
    let c = check(Solver::Ode1, 0.1, &damped);
    assert!((c.step_limit - 0.2).abs() < 1e-9, "{}", c.step_limit);
    assert!(c.is_stable());
    assert!(!check(Solver::Ode1, 0.25, &damped).is_stable());
    // An undamped mode, ω = 10 rad/s: RK4's limit is 2√2/ω, Euler and Heun none.
    let undamped = gains(1.0, 0.0, 100.0);
    let modes = impedance_modes(&undamped);
    assert_eq!(modes.len(), 4);
    assert!(
        modes
            .iter()
            .all(|m| m.0.abs() < 1e-12 && (m.1.abs() - 10.0).abs() < 1e-9),
        "{modes:?}"
    );
    let rk4 = check(Solver::Ode4, 1e-3, &undamped).step_limit;
    assert!((rk4 - 8f64.sqrt() / 10.0).abs() < 1e-8, "{rk4}");
    // |R(iy)|² = 1 + y² for Euler, 1 + y⁴/4 for Heun: unstable at once, up to the 1e-12
    // tolerance on |R| (y ≈ 1.4e-6 for Euler, y ≈ 2e-3 for Heun).
    assert!(check(Solver::Ode1, 1e-3, &undamped).step_limit < 1e-6);
    assert!(check(Solver::Ode2, 1e-3, &undamped).step_limit < 3e-4);
    assert!(!check(Solver::Ode2, 1e-3, &undamped).is_stable());
    // The paper's gains: ω = √10 rad/s, ζ ≈ 1.58; its h = 1e-4 s is far inside the limit.
    let paper = check(Solver::Ode3, 1e-4, &gains(10.0, 100.0, 100.0));
    assert!(paper.is_stable() && paper.step_limit > 0.1, "{paper:?}");
}

fn stiff_run(solver: Solver, step: f64) -> Comparison<PlanarArm<2>, ForceProfile<2>, 2, 2> {
    let force = ForceProfile::new(vec![ForceSegment::new(
        PulseShape::Sin2,
        0.0,
        1.0,
        20.0,
        Vector::<2>::new(0.0, -1.0),
    )
    .unwrap()]);
    let cfg = ComparisonConfig {
        robot: PlanarArm::fum_scara(),
        gains: gains(10.0, 100.0, 1e5),
        equilibrium: Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2),
        methods: vec![Method::Cct],
        solver,
        step,
        singularity_threshold: 1e-2,
        windows: vec![(0.0, 1.0)],
    };
    let mut sim = Comparison::new(cfg, force).unwrap();
    sim.run_until(2.0).unwrap();
    sim
}

#[test]
fn a_diverging_reference_and_model_stop_with_the_reason() {
    let c = check(Solver::Ode4, 0.05, &gains(10.0, 100.0, 1e5));
    assert!(!c.is_stable() && c.growth_over(40) > 1e3, "{c:?}");
    assert!(c.step_limit < 0.03 && c.step_limit > 0.02, "{}", c.step_limit);
    let sim = stiff_run(Solver::Ode4, 0.05);
    let cic = sim.cic_failure().expect("the reference diverges");
    // Past the divergence bound, or first out of the arm's reach: both stop it.
    assert!(
        matches!(cic.error, Error::Diverged { .. } | Error::OutOfReach { .. }),
        "{:?}",
        cic.error
    );
    assert!(cic.time < 2.0);
    assert!(
        sim.cic_peak_displacement() < 1e6,
        "ran on to {:e}",
        sim.cic_peak_displacement()
    );
    let lane = sim.lanes()[0].failure().expect("CCT diverges too");
    assert!(
        matches!(
            lane.error,
            Error::Diverged { .. } | Error::NonFinite { .. } | Error::Singular { .. }
        ),
        "{:?}",
        lane.error
    );
    // Within the limit the same scenario is a result: nothing stops.
    let ok = stiff_run(Solver::Ode4, 0.002);
    assert!(ok.cic_failure().is_none() && ok.lanes()[0].failure().is_none());
    assert!(ok.cic_peak_displacement() < 1e-3);
}

/// The library keeps the CLI's bound on a run: `run_until` refuses, by name and before taking a
/// step, an end time that is not finite or lies more than `MAX_STEPS` steps away; the largest
/// end time within the cap is accepted (and the refused calls left the state untouched).
#[test]
fn a_run_beyond_the_step_cap_is_refused_by_name() {
    let mut sim = stiff_run(Solver::Ode4, 1e-3);
    let done = sim.steps_done();
    let h = 1e-3;
    for end in [
        f64::INFINITY,
        f64::NAN,
        sim.time() + (impmap::sim::MAX_STEPS as f64 + 2.0) * h,
    ] {
        match sim.run_until(end) {
            Err(Error::InvalidParameter { field, reason }) => {
                assert_eq!(field, "end_time");
                assert!(reason.contains("at most 1e9 steps"), "{reason}");
            }
            other => panic!("{end}: {other:?}"),
        }
        assert_eq!(sim.steps_done(), done);
    }
    // A run of exactly the requested length: 500 steps to t = 2.5 s.
    assert_eq!(sim.run_until(2.5).unwrap(), 500);
    assert_eq!(sim.steps_done(), done + 500);
    // An end time already passed takes no step.
    assert_eq!(sim.run_until(1.0).unwrap(), 0);
}
