//! Fuzz target: any text given to the force-log reader (`t,Fx,Fy` CSV, used by scenarios'
//! `force.csv` and by `impmap replay`) is refused with a line-numbered error or yields a
//! log whose interpolation evaluates anywhere; no panic.

#![no_main]

use impmap::force::ForceInput;
use impmap_app::simulate::scenario::read_force_rows;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok((log, line)) = read_force_rows(text, "fuzz.csv") {
        assert!(line >= 2, "a log with rows ends past its header");
        let t = log.times();
        for x in [t[0] - 1.0, t[0], 0.5 * (t[0] + t[t.len() - 1]), t[t.len() - 1] + 1.0] {
            let f = log.force(x);
            assert!(f.iter().all(|v| v.is_finite()), "non-finite force at {x}");
        }
    }
});
