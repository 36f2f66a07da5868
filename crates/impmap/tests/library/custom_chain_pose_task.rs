//! The mapping, law and comparison code is generic over `SerialChain<N, M>`: a robot defined
//! outside the crate, with only the three required methods (the default `J̇`/`K_g` path), plugs
//! in unchanged. Here a planar 3R arm with a 3-D *pose* task `X = (x, y, φ)` — position of the
//! tip and the orientation `φ = θ₁ + θ₂ + θ₃` of the last link — so `J` is square (3×3).
//! For a planar chain `φ` is an exact SO(2) coordinate, so the analytic and geometric Jacobians
//! coincide and LDMM must reproduce CIC exactly under a wrench `(Fx, Fy, τz)` (spec §7).

use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::robot::SerialChain;
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, Matrix, Vector};

/// Planar 3R arm, task `(x [m], y [m], φ [rad])` in the base frame.
#[derive(Debug, Clone, Copy)]
struct Planar3rPose {
    l: [f64; 3],
}

impl Planar3rPose {
    /// `Sₖ = Σ_{i ≥ k} lᵢ (cos φᵢ, sin φᵢ)`: from joint `k` to the tip.
    fn suffix(&self, q: &Vector<3>) -> [[f64; 2]; 3] {
        let mut s = [[0.0; 2]; 3];
        let mut phi = 0.0;
        for i in 0..3 {
            phi += q[i];
            s[i] = [self.l[i] * phi.cos(), self.l[i] * phi.sin()];
        }
        for i in (0..2).rev() {
            s[i][0] += s[i + 1][0];
            s[i][1] += s[i + 1][1];
        }
        s
    }
}

impl SerialChain<3, 3> for Planar3rPose {
    type Pose = Vector<3>;

    fn forward_kinematics(&self, q: &Vector<3>) -> Vector<3> {
        let s = self.suffix(q);
        Vector::<3>::new(s[0][0], s[0][1], q.sum())
    }
    fn jacobian_into(&self, q: &Vector<3>, j: &mut Matrix<3, 3>) {
        let s = self.suffix(q);
        for k in 0..3 {
            j[(0, k)] = -s[k][1];
            j[(1, k)] = s[k][0];
            j[(2, k)] = 1.0;
        }
    }
    fn hessian_into(&self, q: &Vector<3>, h: &mut [Matrix<3, 3>; 3]) {
        let s = self.suffix(q);
        for (jj, hj) in h.iter_mut().enumerate() {
            for k in 0..3 {
                let m = jj.max(k);
                hj[(0, k)] = -s[m][0];
                hj[(1, k)] = -s[m][1];
                hj[(2, k)] = 0.0;
            }
        }
    }
    fn manipulability_scale(&self) -> f64 {
        // det J = l₁ l₂ sin θ₂ (the orientation row removes the third joint's redundancy).
        self.l[0] * self.l[1]
    }
}

fn arm() -> Planar3rPose {
    Planar3rPose { l: [0.4, 0.3, 0.1] }
}

fn q0() -> Vector<3> {
    Vector::<3>::new(0.2, 1.4, -0.6)
}

#[test]
fn the_default_derivatives_match_finite_differences() {
    let (arm, q, qd) = (arm(), q0(), Vector::<3>::new(0.3, -0.7, 1.1));
    let f = Vector::<3>::new(2.0, -5.0, 0.4);
    let kin = arm.kinematic_state(&q, &qd, &f);
    let eps = 1e-6;
    for k in 0..3 {
        let mut dq = Vector::<3>::zeros();
        dq[k] = eps;
        let fd = (arm.forward_kinematics(&(q + dq)) - arm.forward_kinematics(&(q - dq))) / (2.0 * eps);
        assert!((fd - kin.j.column(k)).amax() < 1e-8, "J column {k}");
    }
    let fd_jdot = (arm.jacobian(&(q + qd * eps)) - arm.jacobian(&(q - qd * eps))) / (2.0 * eps);
    assert!((fd_jdot - kin.j_dot).amax() < 1e-8);
    for k in 0..3 {
        let mut dq = Vector::<3>::zeros();
        dq[k] = eps;
        let fd = (arm.jacobian(&(q + dq)).tr_mul(&f) - arm.jacobian(&(q - dq)).tr_mul(&f)) / (2.0 * eps);
        assert!((fd - kin.k_g.column(k)).amax() < 1e-7, "K_g column {k}");
    }
    assert!((kin.k_g - kin.k_g.transpose()).amax() < 1e-15);
    // The orientation row is constant, so its J̇ row vanishes.
    assert!(kin.j_dot.row(2).amax() == 0.0);
}

#[test]
fn ldmm_matches_cic_for_a_pose_task_while_smm_and_cct_do_not() {
    let gains =
        CartesianGains::diagonal([10.0, 10.0, 0.05], [100.0, 100.0, 0.5], [100.0, 100.0, 1.0]).unwrap();
    let pulse = |t0: f64, amplitude: f64, u: [f64; 3]| {
        ForceSegment::new(PulseShape::Sin2, t0, 4.0, amplitude, Vector::<3>::from(u)).unwrap()
    };
    // A push along −y with a twist about z, then a push along −x.
    let force = ForceProfile::new(vec![
        pulse(0.0, 15.0, [0.0, -1.0, 0.0]),
        pulse(1.0, 0.3, [0.0, 0.0, 1.0]),
        pulse(6.0, 15.0, [-1.0, 0.0, 0.0]),
    ]);
    let cfg = ComparisonConfig {
        robot: arm(),
        gains,
        equilibrium: q0(),
        methods: Method::ALL.to_vec(),
        solver: Solver::Ode4,
        step: 1e-3,
        singularity_threshold: 1e-2,
        windows: vec![],
    };
    let mut sim = Comparison::new(cfg, force).unwrap();
    sim.run_until(12.0).unwrap();
    assert!(sim.cic_peak_displacement() > 0.1, "a large displacement");
    for lane in sim.lanes() {
        assert!(lane.failure().is_none(), "{:?}", lane.failure());
        let e = lane.stats().max_error_norm;
        match lane.method() {
            Method::Ldmm => assert!(e < 1e-10, "LDMM {e:e}"),
            m => assert!(e > 1e-3, "{m} {e:e}"),
        }
    }
}
