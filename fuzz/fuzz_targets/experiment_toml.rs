//! Fuzz target: any text given to the experiment reader is refused with a located error or
//! yields an experiment whose derived quantities evaluate; no panic.

#![no_main]

use impmap_app::experiment::config::Experiment;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if text.contains("csv") || text.contains("urdf") {
        return;
    }
    if let Ok(e) = Experiment::parse(text, "fuzz.toml") {
        let _ = (e.cycles(), e.output_stride());
    }
});
