//! What the C call adds to the Rust update: the Panda pose-task update with null space (the
//! shipped experiment's configuration, LDMM) through the core's `Controller::update` and
//! through `impmap_controller_update`, in alternating blocks of the same 5000 cycles within one
//! run (the order swaps every round), so that a noisy, shared machine affects both alike.
//! Prints the medians over rounds of the per-update time of each, and of their ratio.
//!
//! `cargo run --release -p impmap-c --example bench_overhead [ROUNDS]` (default 100)

use impmap::control::{Controller, Input, Mode};
use impmap::mapping::Method;
use impmap::robot::Pose;
use impmap::{with_chain, Vector};
use impmap_app::experiment::chain::config::ChainExperiment;
use impmap_app::experiment::chain::run::controller_config;
use impmap_c::controller::{
    impmap_controller_free, impmap_controller_input, impmap_controller_new, impmap_controller_output,
    impmap_controller_reset, impmap_controller_update,
};
use impmap_c::model::{impmap_model_free, impmap_model_from_urdf};
use impmap_c::{impmap_status, IMPMAP_LDMM, IMPMAP_TASK_POSE};
use std::ffi::CString;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

const BLOCK: usize = 5000;
const BIAS: [f64; 6] = [0.8, -1.1, 2.4, 0.03, 0.02, -0.04];

fn wrench(k: usize) -> [f64; 6] {
    let t = k as f64 * 1e-3;
    let mut w = BIAS;
    w[1] += -25.0 * (t / 2.0).min(1.0);
    w
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let file = root.join("scenarios/panda-experiment.toml");
    let exp = ChainExperiment::load(&file).expect("the shipped experiment reads");
    let toml = CString::new(std::fs::read_to_string(&file).expect("readable")).expect("no NUL");
    let urdf = CString::new(std::fs::read_to_string(root.join("robots/panda/panda.urdf")).expect("readable"))
        .expect("no NUL");
    let tip = CString::new("panda_hand_tcp").expect("no NUL");
    let names = [
        CString::new("panda_finger_joint1").expect("no NUL"),
        CString::new("panda_finger_joint2").expect("no NUL"),
    ];
    let name_ptrs = [names[0].as_ptr(), names[1].as_ptr()];
    let values = [0.0, 0.0];
    let (mut model, mut ctl) = (std::ptr::null_mut(), std::ptr::null_mut());
    // SAFETY: valid strings and arrays; the handles are freed below.
    unsafe {
        let s = impmap_model_from_urdf(
            urdf.as_ptr(),
            std::ptr::null(),
            tip.as_ptr(),
            name_ptrs.as_ptr(),
            values.as_ptr(),
            2,
            IMPMAP_TASK_POSE,
            &mut model,
            std::ptr::null_mut(),
            0,
        );
        assert_eq!(s, impmap_status::IMPMAP_OK);
        let s = impmap_controller_new(
            model,
            toml.as_ptr(),
            IMPMAP_LDMM,
            &mut ctl,
            std::ptr::null_mut(),
            0,
        );
        assert_eq!(s, impmap_status::IMPMAP_OK);
    }
    let (rust_ns, c_ns) = with_chain!(&exp.chain, c, N => {
        let cfg = controller_config::<N, 6, Pose>(&exp, c, Mode::Joint(Method::Ldmm)).expect("config");
        let mut rust = Controller::new(cfg).expect("controller");
        let mut rout = rust.rest_output();
        let q0: Vec<f64> = rust.equilibrium().iter().copied().collect();
        let mut cout = impmap_controller_output::default();
        let mut cin = impmap_controller_input { wrench: [0.0; 6], q: [0.0; 7], qd: [0.0; 7], dt: 1e-3, has_q: 0, has_qd: 0 };
        let mut run_rust = || {
            rust.reset();
            let t0 = Instant::now();
            for k in 0..BLOCK {
                let input = Input::new(Vector::<6>::from(wrench(k)), 1e-3);
                black_box(rust.update(black_box(&input), &mut rout));
            }
            t0.elapsed().as_secs_f64() * 1e9 / BLOCK as f64
        };
        let mut run_c = || {
            // SAFETY: live handles, q0 holds N values.
            unsafe { impmap_controller_reset(ctl, q0.as_ptr(), std::ptr::null(), q0.len(), std::ptr::null_mut()) };
            let t0 = Instant::now();
            for k in 0..BLOCK {
                cin.wrench = wrench(k);
                // SAFETY: live handle and structs.
                black_box(unsafe { impmap_controller_update(ctl, black_box(&cin), &mut cout) });
            }
            t0.elapsed().as_secs_f64() * 1e9 / BLOCK as f64
        };
        let (mut r, mut cc) = (Vec::new(), Vec::new());
        for round in 0..rounds {
            if round % 2 == 0 {
                r.push(run_rust());
                cc.push(run_c());
            } else {
                cc.push(run_c());
                r.push(run_rust());
            }
        }
        // The same commands both ways (the last block's).
        assert_eq!(rout.q_cmd.as_slice(), &cout.q_cmd[..N]);
        (r, cc)
    });
    let ratios: Vec<f64> = c_ns.iter().zip(&rust_ns).map(|(c, r)| c / r).collect();
    println!("rounds {rounds} x {BLOCK} updates each way");
    println!("rust_update_median_ns {:.1}", median(rust_ns));
    println!("c_update_median_ns {:.1}", median(c_ns));
    println!("c_over_rust_median_ratio {:.4}", median(ratios));
    // SAFETY: freed once.
    unsafe {
        impmap_controller_free(ctl);
        impmap_model_free(model);
    }
}
