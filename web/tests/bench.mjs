// WebAssembly timing of the explorer's engine on the canonical scenario, in Node's V8 (the
// engine of Chromium): the call the page's worker makes, 7 times; prints each and the median.
// Compare with `cargo run --release -p impmap-wasm --example canonical_run` (native).
//
//   node web/tests/bench.mjs [target/explorer]
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const dir = path.resolve(process.argv[2] ?? 'target/explorer');
const core = await import(pathToFileURL(path.join(dir, 'pkg/impmap_wasm.js')).href);
core.initSync({ module: fs.readFileSync(path.join(dir, 'pkg/impmap_wasm_bg.wasm')) });
const explorer = new core.Explorer();
const state = core.canonical_state();
const times = [];
for (let k = 0; k < 7; k += 1) {
  const started = performance.now();
  const reply = JSON.parse(explorer.run(state));
  const data = explorer.data();
  const ms = performance.now() - started;
  if (!reply.ok || data.length === 0) throw new Error('the run failed');
  console.log(`wasm run: ${ms.toFixed(1)} ms`);
  times.push(ms);
}
times.sort((a, b) => a - b);
console.log(`wasm median: ${times[3].toFixed(1)} ms (fastest ${times[0].toFixed(1)} ms)`);
const wasm = fs.readFileSync(path.join(dir, 'pkg/impmap_wasm_bg.wasm'));
const { gzipSync } = await import('node:zlib');
console.log(`wasm size: ${wasm.length} bytes, ${gzipSync(wasm, { level: 9 }).length} gzip-compressed (level 9)`);
