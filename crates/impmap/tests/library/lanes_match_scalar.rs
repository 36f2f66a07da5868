//! One scenario's joint models side by side as lanes of the batched engine
//! (`sim::lanes::LaneComparison`) against the scalar engine (`Comparison`): CIC and every
//! model equal the scalar run field for field and bit for bit (the lanes perform the scalar
//! engine's IEEE operations in its order, with no fused multiply–adds, so the test asks for
//! equality), on both instruction-set paths — on the paper's canonical scenario, on a push
//! under which SMM and CCT lose their equilibrium mid-run while LDMM runs on, and on random
//! gains, poses, forces, solvers and method lists.

use super::batch_matches_scalar::{random_cell, scalar, Cell, Rng};
use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::batch::{BatchCell, BatchConfig, CellOutcome, Isa};
use impmap::sim::lanes::LaneComparison;
use impmap::{CartesianGains, Error, Vector};
use proptest::prelude::*;

fn paths() -> Vec<Isa> {
    [Isa::Portable, Isa::Avx2]
        .into_iter()
        .filter(|i| i.available())
        .collect()
}

fn lanes(cfg: &BatchConfig, c: &Cell, isa: Isa) -> CellOutcome {
    let cell = BatchCell {
        robot: c.robot,
        gains: c.gains,
        equilibrium: c.q0,
        force: &c.force,
    };
    let mut l = LaneComparison::new(cfg, cell).unwrap();
    l.run(isa);
    assert_eq!(l.steps_done(), cfg.steps);
    l.outcome()
}

/// The paper's arm and gains at `θ₀ = (0, 90°)` under `force`.
fn paper_cell(force: ForceProfile<2>) -> Cell {
    Cell {
        robot: PlanarArm::fum_scara(),
        gains: CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).unwrap(),
        q0: Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2),
        force,
    }
}

fn windows(f: &ForceProfile<2>) -> Vec<(f64, f64)> {
    f.segments().iter().map(|s| (s.start(), s.end())).collect()
}

/// The canonical scenario (spec §5: ode3, h = 1e-4 s, 20 s, two 20 N sin² pulses, one error
/// window per pulse), summary only, on both paths: CIC and SMM, CCT, LDMM equal the scalar
/// engine's.
#[test]
fn canonical_scenario_equals_scalar_engine() {
    let c = paper_cell(ForceProfile::canonical());
    let cfg = BatchConfig {
        methods: Method::ALL.to_vec(),
        solver: Solver::Ode3,
        step: 1e-4,
        steps: 200_000,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: windows(&c.force),
    };
    let want = scalar(&cfg, &c);
    // The models differ, so a lane given another lane's law or statistics would show.
    let e: Vec<f64> = want.models.iter().map(|m| m.stats.max_error_norm).collect();
    assert!(e[0] != e[1] && e[1] != e[2] && e[0] != e[2], "{e:?}");
    assert!(want.models.iter().all(|m| m.failure.is_none()));
    for isa in paths() {
        let got = lanes(&cfg, &c, isa);
        assert_eq!(got.models.len(), 3);
        assert_eq!(got, want, "on {}", isa.name());
    }
}

/// An 18 N push away from the base at the paper's pose (above the 8–9 N at which CCT loses
/// its static equilibrium): CCT runs into the singularity and stops mid-run; LDMM, SMM and
/// CIC run to the end. The failure (time, error, measure) and everyone's statistics equal
/// the scalar engine's, in the methods' given order (CCT in the last lane), on every solver.
#[test]
fn a_model_failing_mid_run_stops_alone() {
    let push = ForceSegment::new(PulseShape::Sin2, 0.0, 4.0, 18.0, Vector::<2>::new(0.8, 0.6)).unwrap();
    let c = paper_cell(ForceProfile::new(vec![push]));
    for solver in Solver::ALL {
        let cfg = BatchConfig {
            methods: vec![Method::Ldmm, Method::Smm, Method::Cct],
            solver,
            step: 1e-3,
            steps: 5_000,
            singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
            windows: vec![(0.0, 2.0), (2.0, 5.0)],
        };
        let want = scalar(&cfg, &c);
        assert!(want.cic_failure.is_none());
        assert!(want.models[0].failure.is_none(), "{solver}: LDMM holds");
        assert!(want.models[1].failure.is_none(), "{solver}: SMM holds");
        let f = want.models[2]
            .failure
            .as_ref()
            .expect("CCT loses its equilibrium");
        assert!(matches!(f.error, Error::Singular { .. }), "{solver}: {f:?}");
        assert!(f.time > 0.5 && f.time < 4.0, "{solver}: mid-run, {f:?}");
        for isa in paths() {
            assert_eq!(lanes(&cfg, &c, isa), want, "{solver} on {}", isa.name());
        }
    }
}

/// More methods than lanes (two passes, the second with spare lanes), repeated methods and
/// a CIC-only comparison.
#[test]
fn any_method_list_equals_scalar_engine() {
    let mut rng = Rng(0x1A7E_5EED);
    let c = random_cell(&mut rng);
    for methods in [
        vec![Method::Cct, Method::Smm, Method::Ldmm, Method::Cct, Method::Ldmm],
        vec![Method::Smm],
        vec![],
    ] {
        let cfg = BatchConfig {
            methods: methods.clone(),
            solver: Solver::Ode3,
            step: 2e-3,
            steps: 400,
            singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
            windows: vec![(0.1, 0.5)],
        };
        let want = scalar(&cfg, &c);
        for isa in paths() {
            assert_eq!(lanes(&cfg, &c, isa), want, "{methods:?} on {}", isa.name());
        }
    }
}

/// Refused as the scalar engine refuses: a bad step by name, a singular equilibrium.
#[test]
fn bad_lane_comparisons_are_refused() {
    let c = paper_cell(ForceProfile::canonical());
    let cell = BatchCell {
        robot: c.robot,
        gains: c.gains,
        equilibrium: c.q0,
        force: &c.force,
    };
    let cfg = BatchConfig {
        methods: Method::ALL.to_vec(),
        solver: Solver::Ode3,
        step: f64::NAN,
        steps: 10,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: vec![],
    };
    assert!(matches!(
        LaneComparison::new(&cfg, cell),
        Err(Error::InvalidParameter { field, .. }) if field == "step"
    ));
    let ok = BatchConfig { step: 1e-3, ..cfg };
    let singular = BatchCell {
        equilibrium: Vector::<2>::new(0.3, 0.0),
        ..cell
    };
    assert!(matches!(
        LaneComparison::new(&ok, singular),
        Err(Error::Singular { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Random arm, gains, pose and force (pushes up to 120 N, so some models fail), random
    /// solver and step, random method order: the lanes equal the scalar engine.
    #[test]
    fn random_scenarios_equal_scalar_engine(
        seed in 1u64..u64::MAX,
        solver in 0usize..5,
        h in prop::sample::select(vec![1e-3, 4e-3, 2e-2]),
        order in prop::sample::select(vec![
            vec![Method::Smm, Method::Cct, Method::Ldmm],
            vec![Method::Ldmm, Method::Cct, Method::Smm],
            vec![Method::Cct, Method::Ldmm],
            vec![Method::Smm, Method::Ldmm, Method::Smm, Method::Cct],
        ]),
    ) {
        let c = random_cell(&mut Rng(seed));
        let cfg = BatchConfig {
            methods: order,
            solver: Solver::ALL[solver],
            step: h,
            steps: (0.8 / h) as u64,
            singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
            windows: vec![(0.0, 0.3), (0.3, 1.0)],
        };
        let want = scalar(&cfg, &c);
        for isa in paths() {
            prop_assert_eq!(&lanes(&cfg, &c, isa), &want);
        }
    }
}

/// CIC in the register's spare lane (up to three methods) fails and leaves the workspace as
/// the scalar engine's CIC does: a stiff reference beyond its solver's stability limit
/// diverges (and the models' statistics stop at the step it fails, while the models run
/// on), and a push far beyond the arm's reach takes the reference out of the workspace; the
/// same with four methods, where CIC has a pass of its own.
#[test]
fn cic_in_the_spare_lane_fails_as_the_scalar_engine() {
    let stiff = CartesianGains::diagonal([10.0; 2], [100.0; 2], [1e5; 2]).unwrap();
    let push = ForceSegment::new(PulseShape::Sin2, 0.0, 1.0, 20.0, Vector::<2>::new(0.0, 1.0)).unwrap();
    let far = ForceSegment::new(PulseShape::Sin2, 0.0, 2.0, 400.0, Vector::<2>::new(0.8, 0.6)).unwrap();
    let (mut failed, mut left) = (0, 0);
    for (gains, force, solver, h) in [
        (stiff, push, Solver::Ode4, 0.05),
        (stiff, push, Solver::Ode1, 0.03),
        (stiff, push, Solver::Ode3, 0.04),
        (
            paper_cell(ForceProfile::canonical()).gains,
            far,
            Solver::Ode3,
            1e-3,
        ),
    ] {
        let c = Cell {
            gains,
            ..paper_cell(ForceProfile::new(vec![force]))
        };
        for methods in [
            vec![Method::Cct],
            vec![Method::Ldmm, Method::Smm],
            Method::ALL.to_vec(),
            vec![Method::Smm, Method::Cct, Method::Ldmm, Method::Smm],
        ] {
            let cfg = BatchConfig {
                methods: methods.clone(),
                solver,
                step: h,
                steps: (2.5 / h) as u64,
                singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
                windows: vec![(0.0, 0.5)],
            };
            let want = scalar(&cfg, &c);
            failed += usize::from(want.cic_failure.is_some());
            left += usize::from(want.cic_left_workspace.is_some());
            for isa in paths() {
                assert_eq!(
                    lanes(&cfg, &c, isa),
                    want,
                    "{solver} {methods:?} on {}",
                    isa.name()
                );
            }
        }
    }
    assert!(
        failed >= 8 && left >= 4,
        "CIC failed {failed} times, left the workspace {left}"
    );
}
