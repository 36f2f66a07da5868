//! Fuzz target: any text given to the planar scenario reader is refused with a located error
//! or yields a scenario whose preflight (stability limit, pulse checks) evaluates; no panic.
//! Inputs naming files (`csv`, `urdf`) are skipped: the harness must not read the machine's
//! files, and the force-log reader has its own target.

#![no_main]

use impmap_app::simulate::scenario::Scenario;
use impmap_app::verdict::preflight;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if text.contains("csv") || text.contains("urdf") {
        return;
    }
    if let Ok(s) = Scenario::parse(text, "fuzz.toml", None) {
        let _ = preflight(&s.preflight(), false);
        let _ = s.windows();
        let _ = (s.steps(), s.output_stride());
    }
});
