//! Native timing of the explorer's engine on the canonical scenario: the same call the page's
//! worker makes (`Explorer::run`: validation, the 200,000 ode3 steps of the four models, the
//! sampled series and the summary JSON), run 7 times; prints each time and the median.
//! Compare with `node web/tests/bench.mjs`, the same call compiled to WebAssembly.
//!
//! `cargo run --release -p impmap-wasm --example canonical_run`

use impmap_wasm::state::State;
use impmap_wasm::Explorer;
use std::time::Instant;

fn main() {
    let state = State::canonical().to_json();
    let mut explorer = Explorer::new();
    let mut times = Vec::new();
    for _ in 0..7 {
        let started = Instant::now();
        let reply = explorer.run(&state);
        let data = explorer.data();
        let ms = started.elapsed().as_secs_f64() * 1e3;
        assert!(reply.starts_with(r#"{"ok":true"#) && !data.is_empty());
        println!("native run: {ms:.1} ms");
        times.push(ms);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "native median: {:.1} ms (fastest {:.1} ms)",
        times[times.len() / 2],
        times[0]
    );
}
