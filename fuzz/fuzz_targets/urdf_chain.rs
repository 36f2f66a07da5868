//! Fuzz target: any text given to the URDF reader either is refused with an error or yields a
//! chain whose kinematics and dynamics evaluate without a panic.

#![no_main]

use impmap::robot::{chain_from_urdf_str, AnyChain, ChainSelection, GRAVITY};
use impmap::{with_chain, Vector};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for tip in ["tool", "tip", "tool0", "b", "link2", "panda_hand_tcp"] {
        let sel = ChainSelection::to_tip(tip);
        let Ok(spec) = chain_from_urdf_str(text, "fuzz.urdf", &sel) else {
            continue;
        };
        let Ok(chain) = AnyChain::new(&spec) else {
            continue;
        };
        with_chain!(&chain, c, N => {
            let q = Vector::<N>::from_element(0.3);
            let w = Vector::<6>::from_element(1.0);
            let mut kin = impmap::robot::KinematicState::<N, 6, impmap::robot::Pose>::default();
            c.kinematics_into(&q, &q, &w, &mut kin);
            let _ = c.mass_matrix(&q);
            let _ = c.inverse_dynamics(&q, &q, &q, &GRAVITY);
            let _ = impmap::robot::SerialChain::<N, 6>::singularity_measure(c, &kin.j);
        });
    }
});
