//! The fixed-step solvers: observed global orders 1–5 on a forced mass–spring–damper with a
//! closed-form solution (CIC with diagonal gains), stage times as in the published tableaux
//! (Simulink's ode1–ode5), exact quadrature of polynomials up to degree p − 1, and the force
//! sampled by the laws at every stage's own time.

use impmap::force::FnForce;
use impmap::integrate::{OdeSystem, PhaseState, Solver};
use impmap::law::{CicLaw, JointLaw};
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Result, Vector};
use std::cell::RefCell;

/// Per-axis gains `(m, d, k)`, all underdamped.
const AXES: [(f64, f64, f64); 2] = [(1.0, 0.5, 9.0), (2.0, 1.2, 8.0)];
/// Per-axis force `A sin(ω t)`: `(A, ω)`.
const DRIVE: [(f64, f64); 2] = [(2.0, 1.7), (-1.5, 2.3)];
const X0: [f64; 2] = [0.05, -0.02];
const V0: [f64; 2] = [-0.1, 0.3];
const T_END: f64 = 4.0;

/// Exact `(x(t), ẋ(t))` of `m ẍ + d ẋ + k x = A sin(ω t)` from `(x0, v0)` at `t = 0`.
fn exact(axis: usize, t: f64) -> (f64, f64) {
    let (m, d, k) = AXES[axis];
    let (a_f, w) = DRIVE[axis];
    // Particular solution a sin ωt + b cos ωt.
    let (p, q) = (k - m * w * w, d * w);
    let den = p * p + q * q;
    let (a, b) = (a_f * p / den, -a_f * q / den);
    let sigma = d / (2.0 * m);
    let wd = (k / m - sigma * sigma).sqrt();
    let c1 = X0[axis] - b;
    let c2 = (V0[axis] + sigma * c1 - a * w) / wd;
    let (s, c) = (wd * t).sin_cos();
    let env = (-sigma * t).exp();
    let x = env * (c1 * c + c2 * s) + a * (w * t).sin() + b * (w * t).cos();
    let v = env * ((-sigma * c1 + wd * c2) * c + (-sigma * c2 - wd * c1) * s) + a * w * (w * t).cos()
        - b * w * (w * t).sin();
    (x, v)
}

fn drive(t: f64) -> Vector<2> {
    Vector::<2>::new(
        DRIVE[0].0 * (DRIVE[0].1 * t).sin(),
        DRIVE[1].0 * (DRIVE[1].1 * t).sin(),
    )
}

/// Max abs error at `T_END` of `solver` with `n` steps.
fn global_error(solver: Solver, n: usize) -> f64 {
    let gains = CartesianGains::diagonal(
        [AXES[0].0, AXES[1].0],
        [AXES[0].1, AXES[1].1],
        [AXES[0].2, AXES[1].2],
    )
    .unwrap();
    let law = CicLaw::new(gains);
    let force = FnForce(drive);
    let sys = law.driven_by(&force);
    let h = T_END / n as f64;
    let mut y = PhaseState::new(Vector::from(X0), Vector::from(V0));
    for i in 0..n {
        y = solver.step(&sys, i as f64 * h, &y, h).unwrap();
    }
    let mut err: f64 = 0.0;
    for axis in 0..2 {
        let (x, v) = exact(axis, T_END);
        err = err.max((y.pos[axis] - x).abs()).max((y.vel[axis] - v).abs());
    }
    err
}

#[test]
fn closed_form_is_a_solution() {
    // The reference itself: initial values, and the ODE residual by central differences.
    for axis in 0..2 {
        let (x, v) = exact(axis, 0.0);
        assert!((x - X0[axis]).abs() < 1e-15 && (v - V0[axis]).abs() < 1e-15);
        let (m, d, k) = AXES[axis];
        for t in [0.3, 1.1, 2.9] {
            let e = 1e-4;
            let (xp, vp) = exact(axis, t + e);
            let (xm, vm) = exact(axis, t - e);
            let (x, v) = exact(axis, t);
            assert!(((xp - xm) / (2.0 * e) - v).abs() < 1e-7);
            let acc = (vp - vm) / (2.0 * e);
            assert!((m * acc + d * v + k * x - drive(t)[axis]).abs() < 1e-6);
        }
    }
}

#[test]
fn observed_global_orders_are_one_to_five() {
    // Step counts in each solver's asymptotic range, coarse enough for ode5 to stay far above
    // roundoff (its error at the finer step is ~2e-11, far above the ~1e-14 roundoff).
    for (solver, n) in [
        (Solver::Ode1, 4000),
        (Solver::Ode2, 400),
        (Solver::Ode3, 200),
        (Solver::Ode4, 200),
        (Solver::Ode5, 200),
    ] {
        let coarse = global_error(solver, n);
        let fine = global_error(solver, 2 * n);
        let order = (coarse / fine).log2();
        assert!(
            (order - f64::from(solver.order())).abs() < 0.15,
            "{solver}: observed order {order:.3} (errors {coarse:e}, {fine:e})"
        );
    }
}

/// `ẏ = g(t)` in the first position component, recording every time it is evaluated at.
struct Quadrature<G> {
    g: G,
    times: RefCell<Vec<f64>>,
}

impl<G: Fn(f64) -> f64> OdeSystem for Quadrature<G> {
    type State = PhaseState<1>;
    fn derivative(&self, t: f64, _y: &PhaseState<1>) -> Result<PhaseState<1>> {
        self.times.borrow_mut().push(t);
        Ok(PhaseState::new(
            Vector::<1>::new((self.g)(t)),
            Vector::<1>::zeros(),
        ))
    }
}

/// The abscissae `cᵢ` of Simulink's fixed-step solvers: Euler, Heun, Bogacki–Shampine,
/// classical Runge–Kutta, Dormand–Prince.
fn published_nodes(solver: Solver) -> Vec<f64> {
    match solver {
        Solver::Ode1 => vec![0.0],
        Solver::Ode2 => vec![0.0, 1.0],
        Solver::Ode3 => vec![0.0, 0.5, 0.75],
        Solver::Ode4 => vec![0.0, 0.5, 0.5, 1.0],
        Solver::Ode5 => vec![0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0],
    }
}

#[test]
fn stages_are_evaluated_at_their_own_times() {
    let (t0, h) = (0.3, 0.2);
    for solver in Solver::ALL {
        let sys = Quadrature {
            g: |t: f64| t * t,
            times: RefCell::new(Vec::new()),
        };
        solver
            .step(&sys, t0, &PhaseState::new(Vector::zeros(), Vector::zeros()), h)
            .unwrap();
        let times = sys.times.into_inner();
        let nodes = published_nodes(solver);
        assert_eq!(times.len(), nodes.len(), "{solver}");
        assert_eq!(solver.stages(), nodes.len(), "{solver}");
        for (t, c) in times.iter().zip(&nodes) {
            assert!(
                (t - (t0 + c * h)).abs() < 1e-15,
                "{solver}: stage at {t}, expected {}",
                t0 + c * h
            );
        }
    }
}

#[test]
fn polynomials_below_the_order_are_integrated_exactly() {
    let (t0, h) = (0.3, 0.2);
    let step = |solver: Solver, q: i32| {
        let sys = Quadrature {
            g: move |t: f64| t.powi(q),
            times: RefCell::new(Vec::new()),
        };
        let y = solver
            .step(&sys, t0, &PhaseState::new(Vector::zeros(), Vector::zeros()), h)
            .unwrap();
        let exact = ((t0 + h).powi(q + 1) - t0.powi(q + 1)) / f64::from(q + 1);
        (y.pos[0] - exact).abs()
    };
    for solver in Solver::ALL {
        let p = solver.order() as i32;
        for q in 0..p {
            assert!(step(solver, q) < 1e-15, "{solver}: t^{q} not exact");
        }
    }
    // The force-sampling bound is sharp for the lower orders: t^p is no longer exact.
    for solver in [Solver::Ode1, Solver::Ode2, Solver::Ode3, Solver::Ode4] {
        let p = solver.order() as i32;
        assert!(step(solver, p) > 1e-9, "{solver}: t^{p} unexpectedly exact");
    }
}

#[test]
fn laws_sample_the_force_at_each_stage_time() {
    let gains = CartesianGains::diagonal([10.0; 2], [100.0; 2], [100.0; 2]).unwrap();
    let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
    let (t0, h) = (1.25, 0.01);
    for solver in Solver::ALL {
        let expected: Vec<f64> = published_nodes(solver).iter().map(|c| t0 + c * h).collect();
        let times = RefCell::new(Vec::new());
        let force = FnForce(|t: f64| {
            times.borrow_mut().push(t);
            Vector::<2>::new(t * t, -t)
        });
        let cic = CicLaw::new(gains);
        solver
            .step(
                &cic.driven_by(&force),
                t0,
                &PhaseState::new(Vector::zeros(), Vector::zeros()),
                h,
            )
            .unwrap();
        for method in Method::ALL {
            let law = JointLaw::new(method, PlanarArm::fum_scara(), gains, q0).unwrap();
            solver
                .step(
                    &law.driven_by(&force),
                    t0,
                    &PhaseState::new(q0, Vector::zeros()),
                    h,
                )
                .unwrap();
        }
        let times = times.into_inner();
        assert_eq!(times.len(), 4 * expected.len(), "{solver}");
        for (i, t) in times.iter().enumerate() {
            let e = expected[i % expected.len()];
            assert!(
                (t - e).abs() < 1e-15,
                "{solver}: force sampled at {t}, expected {e}"
            );
        }
    }
}
