// Runs the comparison off the page's main thread: the core, compiled to WebAssembly, takes the
// explorer's state (JSON) and answers the summary; the sampled series come back as one
// Float64Array, transferred, not copied.
import init, { Explorer } from './pkg/impmap_wasm.js';

const ready = init().then(() => new Explorer());

self.onmessage = async (event) => {
  const { id, state } = event.data;
  let explorer;
  try {
    explorer = await ready;
  } catch (e) {
    self.postMessage({ id, reply: { ok: false, field: 'page', message: `the WebAssembly core could not be loaded: ${e}` } });
    return;
  }
  const started = performance.now();
  const reply = JSON.parse(explorer.run(state));
  const runMs = performance.now() - started;
  if (!reply.ok) {
    self.postMessage({ id, reply, runMs });
    return;
  }
  const data = explorer.data();
  self.postMessage({ id, reply, runMs, data }, [data.buffer]);
};
