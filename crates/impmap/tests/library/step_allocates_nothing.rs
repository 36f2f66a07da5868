//! A warmed-up step allocates nothing: the comparison of all four models and every solver's
//! step of each law, counted by a global allocator that tallies allocations per thread.

use impmap::force::ForceProfile;
use impmap::integrate::{PhaseState, Solver};
use impmap::law::{CicLaw, JointLaw};
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Vector};

use crate::common;

use common::counting::allocations_in;

fn gains() -> CartesianGains<2> {
    CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).unwrap()
}

#[test]
fn the_counter_sees_allocations() {
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 64]))) >= 1);
}

#[test]
fn the_counter_ignores_other_threads() {
    // All the tests share one binary and its allocator: another thread's allocations, made
    // while this one measures, must not count here.
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    let stop = AtomicBool::new(false);
    let made = AtomicU64::new(0);
    std::thread::scope(|s| {
        s.spawn(|| {
            while !stop.load(Ordering::Relaxed) {
                drop(std::hint::black_box(vec![1u8; 64]));
                made.fetch_add(1, Ordering::Relaxed);
            }
        });
        let start = made.load(Ordering::Relaxed);
        let n = allocations_in(|| {
            while made.load(Ordering::Relaxed) < start + 10_000 {
                std::hint::spin_loop();
            }
        });
        stop.store(true, Ordering::Relaxed);
        assert_eq!(n, 0, "{n} allocations of another thread counted here");
    });
}

#[test]
fn comparison_step_allocates_nothing() {
    for solver in Solver::ALL {
        let cfg = ComparisonConfig {
            robot: PlanarArm::fum_scara(),
            gains: gains(),
            equilibrium: Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2),
            methods: Method::ALL.to_vec(),
            solver,
            step: 1e-4,
            singularity_threshold: 1e-2,
            windows: vec![(0.0, 10.0), (10.0, 20.0)],
        };
        let mut sim = Comparison::new(cfg, ForceProfile::canonical()).unwrap();
        for _ in 0..10 {
            sim.step();
        }
        let n = allocations_in(|| {
            for _ in 0..10_000 {
                sim.step();
            }
        });
        assert_eq!(n, 0, "{solver}: {n} allocations in 10,000 comparison steps");
        assert_eq!(sim.steps_done(), 10_010);
        assert!(sim.cic_peak_displacement() > 0.0);
    }
}

#[test]
fn a_failing_lane_allocates_nothing() {
    // The error raised when a model stops carries plain numbers only.
    let q2: f64 = 1.2;
    let x0 = Vector::<2>::new(0.4 + 0.3 * q2.cos(), 0.3 * q2.sin());
    let pulse =
        impmap::force::ForceSegment::new(impmap::force::PulseShape::Sin2, 0.0, 4.0, 10.0, x0).unwrap();
    let cfg = ComparisonConfig {
        robot: PlanarArm::fum_scara(),
        gains: gains(),
        equilibrium: Vector::<2>::new(0.0, q2),
        methods: Method::ALL.to_vec(),
        solver: Solver::Ode3,
        step: 1e-3,
        singularity_threshold: 1e-2,
        windows: vec![],
    };
    let mut sim = Comparison::new(cfg, ForceProfile::new(vec![pulse])).unwrap();
    sim.step();
    let n = allocations_in(|| {
        sim.run_until(6.0).unwrap();
    });
    assert!(sim.lanes().iter().any(|l| l.failure().is_some()));
    assert_eq!(n, 0);
}

#[test]
fn solver_steps_of_every_law_allocate_nothing() {
    let force = ForceProfile::canonical();
    let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
    let cic = CicLaw::new(gains());
    let joint = Method::ALL.map(|m| JointLaw::new(m, PlanarArm::fum_scara(), gains(), q0).unwrap());
    for solver in Solver::ALL {
        let h = 1e-3;
        let mut y_cic = PhaseState::new(Vector::<2>::zeros(), Vector::zeros());
        let mut y_joint = [PhaseState::new(q0, Vector::zeros()); 3];
        let n = allocations_in(|| {
            for i in 0..1000 {
                let t = f64::from(i) * h;
                y_cic = solver.step(&cic.driven_by(&force), t, &y_cic, h).unwrap();
                for (law, y) in joint.iter().zip(y_joint.iter_mut()) {
                    *y = solver.step(&law.driven_by(&force), t, y, h).unwrap();
                }
            }
        });
        assert_eq!(n, 0, "{solver}");
        assert!(y_cic.pos.norm() > 0.0);
    }
}
