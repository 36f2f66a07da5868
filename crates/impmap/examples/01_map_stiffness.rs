//! Map the paper's Cartesian impedance (Table 1) to joint space with each method at one state
//! of the FUM SCARA, print the three images, and map each back to Cartesian space.
//!
//! Run with `cargo run --release -p impmap --example 01_map_stiffness`.

use impmap::mapping::{map_to_cartesian, map_to_joint, JointStiffness, Method};
use impmap::robot::{PlanarArm, SerialChain};
use impmap::{CartesianImpedance, Matrix, Vector};

fn show(name: &str, unit: &str, m: &Matrix<2, 2>) {
    println!(
        "  {name:<5} = [[{:9.4}, {:9.4}], [{:9.4}, {:9.4}]] {unit}",
        m[(0, 0)],
        m[(0, 1)],
        m[(1, 0)],
        m[(1, 1)]
    );
}

fn main() -> Result<(), impmap::Error> {
    let arm = PlanarArm::fum_scara(); // l₁ = 0.4 m, l₂ = 0.3 m
    let q = Vector::<2>::new(0.3, 1.2); // θ [rad], away from the equilibrium (0, π/2)
    let qd = Vector::<2>::new(0.5, -0.8); // θ̇ [rad/s]
    let f = Vector::<2>::new(0.0, -20.0); // external force at the tip, base frame [N]
    let kin = arm.kinematic_state(&q, &qd, &f); // X, J, J̇ and K_g(θ, F), exact
    let cart = CartesianImpedance::diagonal([10.0; 2], [100.0; 2], [100.0; 2]); // kg, N·s/m, N/m

    println!(
        "θ = ({:.3}, {:.3}) rad, θ̇ = ({}, {}) rad/s, F = ({}, {}) N",
        q[0], q[1], qd[0], qd[1], f[0], f[1]
    );
    println!(
        "X = ({:.4}, {:.4}) m, |sin θ₂| = {:.4}\n",
        kin.x[0],
        kin.x[1],
        arm.singularity_measure(&kin.j)
    );
    for method in Method::ALL {
        let joint = map_to_joint(method, &kin, &cart);
        println!("{method}:");
        show("M_θ", "kg·m²", &joint.mass);
        show("D_θ", "N·m·s/rad", &joint.damping);
        match &joint.stiffness {
            JointStiffness::Joint(k) => show("K_θ", "N·m/rad", k),
            JointStiffness::Quasi(k) => show("K'_θ", "N (acts on X − X₀)", k),
        }
        let back = map_to_cartesian(method, &kin, &joint)?;
        let err = (back.mass - cart.mass)
            .amax()
            .max((back.damping - cart.damping).amax())
            .max((back.stiffness - cart.stiffness).amax());
        println!("  back to Cartesian: max deviation from (M_x, D_x, K_x) = {err:.1e}\n");
    }
    Ok(())
}
