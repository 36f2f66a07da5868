// The explorer in a real browser: Debian's Chromium steered by playwright-core (no browser
// download). tools/test-suites/browser.sh builds the page, starts `impmap explore` and sets:
//   EXPLORER_URL  the served page, e.g. http://127.0.0.1:40123/
//   IMPMAP_BIN    the impmap binary (to run the scenario the page downloads)
//   OUT_DIR       where screenshots, downloads and timings go (CI artefacts)
//   CHROMIUM      the browser [default /usr/bin/chromium]
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';

const URL_ = process.env.EXPLORER_URL;
const BIN = process.env.IMPMAP_BIN;
const OUT = process.env.OUT_DIR ?? 'target/browser-test';
assert.ok(URL_, 'EXPLORER_URL must name the served explorer');
assert.ok(BIN, 'IMPMAP_BIN must name the impmap binary');
fs.mkdirSync(OUT, { recursive: true });

let browser;
before(async () => {
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
});
after(async () => {
  await browser?.close();
});

async function open(hash = '', viewport = { width: 1280, height: 800 }) {
  const context = await browser.newContext({ viewport, acceptDownloads: true });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(URL_ + hash);
  await waitForRuns(page, 1);
  return { page, context, errors };
}

const runs = (page) => page.evaluate(() => Number(document.body.dataset.runs ?? 0));

async function waitForRuns(page, n) {
  await page.waitForFunction((k) => Number(document.body.dataset.runs ?? 0) >= k, n, { timeout: 60_000 });
}

/// Waits until the page has answered every change (no run in flight or queued).
async function settle(page) {
  await page.waitForFunction(() => !window.explorer.inFlight && !window.explorer.pending, null, { timeout: 60_000 });
}

const pageSummary = async (page) => JSON.parse(await page.textContent('#summary-json'));

/// Rust's `{:.3e}`, as the page and the command line's table print a length.
const sci = (v) => v.toExponential(3).replace('e+', 'e');

test('the summary of the canonical scenario equals the command line\'s summary.json', async () => {
  const { page, context, errors } = await open();
  const shown = await pageSummary(page);
  // The scenario the page downloads, run by `impmap simulate`.
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#download-toml')]);
  const toml = path.join(OUT, 'explorer.toml');
  await download.saveAs(toml);
  const simOut = path.join(OUT, 'simulate');
  execFileSync(BIN, ['simulate', toml, '--out', simOut], { stdio: 'pipe' });
  const cli = JSON.parse(fs.readFileSync(path.join(simOut, 'summary.json'), 'utf8'));
  // The canonical scenario embedded in the binary (`impmap paper`).
  const paperOut = path.join(OUT, 'paper');
  execFileSync(BIN, ['paper', '--out', paperOut], { stdio: 'pipe' });
  const paper = JSON.parse(fs.readFileSync(path.join(paperOut, 'summary.json'), 'utf8'));
  // Every number agrees to its last printed digit, and to within 1e-12 relative in full: the
  // browser's sin and cos (Rust's libm, compiled in) may differ from the native C library's in
  // the last bit, which moves a few results by an ulp or two (see BENCHMARKS.md, section 10).
  let worst = 0;
  const close = (a, b, where) => {
    if (typeof a === 'number' && typeof b === 'number') {
      assert.equal(sci(a), sci(b), where);
      const rel = a === b ? 0 : Math.abs(a - b) / Math.max(Math.abs(a), Math.abs(b));
      worst = Math.max(worst, rel);
      assert.ok(rel <= 1e-12, `${where}: ${a} vs ${b}`);
    } else if (a && typeof a === 'object') {
      assert.deepEqual(Object.keys(a).sort(), Object.keys(b ?? {}).sort(), where);
      for (const k of Object.keys(a)) close(a[k], b[k], `${where}.${k}`);
    } else {
      assert.deepEqual(a, b, where);
    }
  };
  for (const reference of [cli, paper]) {
    close(shown.models, reference.models, 'models');
    close(shown.cic, reference.cic, 'cic');
    for (const k of ['steps', 'end_time', 'step', 'solver', 'robot', 'link_lengths', 'output_interval', 'samples', 'gains']) {
      close(shown[k], reference[k], k);
    }
  }
  fs.writeFileSync(path.join(OUT, 'summary-agreement.json'), `${JSON.stringify({ worst_relative_difference: worst }, null, 2)}\n`);
  console.log(`page vs command line: largest relative difference ${worst.toExponential(2)}`);
  // The table prints the same digits as the command line's table.
  for (const [label, m] of Object.entries(cli.models)) {
    for (const key of ['max_error_norm', 'max_error_x', 'max_error_y', 'final_error_norm']) {
      const cell = await page.textContent(`#summary tr[data-model="${label}"] td[data-key="${key}"]`);
      assert.equal(cell, sci(m[key]), `${label}.${key}`);
    }
    const sing = await page.textContent(`#summary tr[data-model="${label}"] td[data-key="min_singularity_measure"]`);
    assert.equal(sing, m.min_singularity_measure.toFixed(4));
  }
  assert.ok(cli.models.LDMM.max_error_norm < 1e-9);
  assert.deepEqual(errors, []);
  await context.close();
});

test('the amplitude slider: SMM\'s error grows, LDMM\'s stays below 1e-9; updates are timed', async () => {
  const { page, context, errors } = await open();
  const before20 = await pageSummary(page);
  const slider = page.locator('#pulse-0-amplitude-range');
  await slider.focus();
  // Keyboard-operable: 20 presses of 0.5 N take the first pulse from 20 N to 30 N.
  for (let k = 0; k < 20; k += 1) await page.keyboard.press('ArrowRight');
  await settle(page);
  assert.equal(await page.inputValue('#pulse-0-amplitude'), '30');
  const after30 = await pageSummary(page);
  assert.ok(after30.models.SMM.max_error_norm > before20.models.SMM.max_error_norm * 1.2,
    `SMM ${before20.models.SMM.max_error_norm} -> ${after30.models.SMM.max_error_norm}`);
  assert.ok(after30.models.LDMM.max_error_norm < 1e-9, `LDMM ${after30.models.LDMM.max_error_norm}`);
  // Time from one control change to the updated page, several times (recorded, not asserted).
  const samples = [];
  for (let k = 0; k < 7; k += 1) {
    const n = await runs(page);
    await page.keyboard.press(k % 2 ? 'ArrowLeft' : 'ArrowRight');
    await waitForRuns(page, n + 1);
    await settle(page);
    samples.push(await page.evaluate(() => ({
      first_update: Number(document.body.dataset.updateMs),
      full_update: Number(document.body.dataset.fullMs),
      full_run: Number(document.body.dataset.runMs),
      preview_error_m: Number(document.body.dataset.previewError),
    })));
  }
  const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];
  const timing = {
    scenario: 'canonical, first pulse at 30 N, 200,000 ode3 steps (preview: 20,000 steps of 1 ms)',
    first_update_ms_median: median(samples.map((s) => s.first_update)),
    full_update_ms_median: median(samples.map((s) => s.full_update)),
    full_run_ms_median: median(samples.map((s) => s.full_run)),
    preview_error_m_max: Math.max(...samples.map((s) => s.preview_error_m)),
    samples,
  };
  fs.writeFileSync(path.join(OUT, 'timing.json'), `${JSON.stringify(timing, null, 2)}\n`);
  console.log(`explorer update after a change: preview drawn after ${timing.first_update_ms_median} ms, full run drawn after ${timing.full_update_ms_median} ms (its wasm run ${timing.full_run_ms_median} ms); preview within ${timing.preview_error_m_max} m`);
  assert.deepEqual(errors, []);
  await context.close();
});

test('screenshots at desktop and phone width, readable without horizontal scrolling', async () => {
  const desktop = await open('', { width: 1280, height: 800 });
  await settle(desktop.page);
  // Scrub the animation to the middle of the second pulse, where the arms part.
  await desktop.page.fill('#time', '1250');
  assert.equal(await desktop.page.textContent('#time-value'), '12.50 s');
  await desktop.page.screenshot({ path: path.join(OUT, 'explorer-desktop.png') });
  await desktop.context.close();
  const phone = await open('', { width: 390, height: 844 });
  const overflow = await phone.page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  assert.ok(overflow <= 0, `the page is ${overflow} px wider than a phone's screen`);
  await phone.page.screenshot({ path: path.join(OUT, 'explorer-phone.png') });
  await phone.page.screenshot({ path: path.join(OUT, 'explorer-phone-full.png'), fullPage: true });
  // Every control has a label.
  const unlabelled = await phone.page.evaluate(() => [...document.querySelectorAll('input, select, button')]
    .filter((el) => !(el.labels?.length || el.getAttribute('aria-label') || el.textContent.trim()))
    .map((el) => el.id || el.outerHTML));
  assert.deepEqual(unlabelled, []);
  await phone.context.close();
});

test('a malformed state in the URL gets a clear message, and the canonical scenario runs', async () => {
  for (const [hash, expected] of [
    ['#state=%7Bnot-json', 'not valid JSON'],
    ['#state=%E0%A4%A', 'percent-encoding'],
    [`#state=${encodeURIComponent(JSON.stringify({ robot: { kind: 'fum-scara' }, colour: 3 }))}`, 'cannot be read'],
    ['#nonsense', 'no “#state=…” part'],
  ]) {
    const { page, context, errors } = await open(hash);
    const message = page.locator('#message');
    await message.waitFor({ state: 'visible' });
    const text = await message.textContent();
    assert.match(text, /This link's state cannot be used/, hash);
    assert.ok(text.includes(expected), `${hash}: ${text}`);
    assert.match(text, /canonical scenario instead/);
    const shown = await pageSummary(page);
    assert.ok(shown.models.LDMM.max_error_norm < 1e-9, 'the canonical scenario ran');
    assert.deepEqual(errors, []);
    await context.close();
  }
});

test('gains that are not positive definite are explained and the previous result stays', async () => {
  const { page, context, errors } = await open();
  const before = await page.textContent('#summary-json');
  const beforeTable = await page.textContent('#summary');
  const n = await runs(page);
  await page.fill('#mass-xx', '-1');
  const message = page.locator('#message');
  await message.waitFor({ state: 'visible' });
  const text = await message.textContent();
  assert.match(text, /gains\.mass/);
  assert.match(text, /not positive definite/);
  assert.match(text, /previous result/);
  assert.equal(await page.getAttribute('#mass-xx', 'aria-invalid'), 'true');
  await settle(page);
  assert.equal(await runs(page), n, 'no new result');
  assert.equal(await page.textContent('#summary-json'), before);
  assert.equal(await page.textContent('#summary'), beforeTable);
  // An indefinite stiffness too.
  await page.fill('#mass-xx', '10');
  await waitForRuns(page, n + 1);
  await page.fill('#stiffness-xy', '500');
  await message.waitFor({ state: 'visible' });
  assert.match(await message.textContent(), /gains\.stiffness.*indefinite/);
  await page.fill('#stiffness-xy', '0');
  await waitForRuns(page, n + 2);
  await settle(page);
  assert.equal(await message.isVisible(), false);
  assert.equal(await page.textContent('#summary-json'), before, 'back to the canonical result');
  assert.deepEqual(errors, []);
  await context.close();
});

test('a model that reaches a singularity is shown stopping, where and when', async () => {
  const state = {
    robot: { kind: 'fum-scara', link_lengths: null },
    equilibrium_deg: [0, 30],
    gains: { mass: [[10, 0], [0, 10]], damping: [[100, 0], [0, 100]], stiffness: [[100, 0], [0, 100]], damping_ratio: null },
    force: [{ shape: 'sin2', start: 0, duration: 5, amplitude: 60, direction: [1, 0.2], rise: null }],
    solver: 'ode3', step: 1e-4, end_time: 8, singularity_threshold: 0.01,
  };
  const { page, context, errors } = await open(`#state=${encodeURIComponent(JSON.stringify(state))}`);
  const shown = await pageSummary(page);
  const failed = Object.entries(shown.models).filter(([, m]) => m.failure);
  assert.ok(failed.length > 0, JSON.stringify(shown.models));
  let blamedOnReach = 0;
  for (const [label, m] of failed) {
    const cell = await page.textContent(`#summary tr[data-model="${label}"] td[data-key="failure"]`);
    assert.ok(cell.startsWith(`stopped at t = ${m.failure.time.toFixed(4)} s: `), cell);
    assert.ok(cell.includes('singular configuration'), cell);
    if (cell.includes("left the robot's reachable workspace")) blamedOnReach += 1;
  }
  // The 60 N push carries the reference beyond the arm's reach: a model stopping after that
  // (LDMM, which follows it exactly) names it as the cause.
  assert.ok(blamedOnReach > 0, JSON.stringify(shown.models));
  await page.screenshot({ path: path.join(OUT, 'explorer-singularity.png') });
  assert.deepEqual(errors, []);
  await context.close();
});

test('dragging the arm\'s tip moves the equilibrium; pushing with the mouse sets the first pulse', async () => {
  const { page, context, errors } = await open();
  await settle(page);
  const tip = await page.evaluate(() => window.explorer.toClient(...window.explorer.run.reply.arm0[2]));
  // Drag the tip 40 px to the left: a new equilibrium, still on the elbow-up branch.
  const n = await runs(page);
  await page.mouse.move(tip[0], tip[1]);
  await page.mouse.down();
  for (let k = 1; k <= 4; k += 1) await page.mouse.move(tip[0] - 10 * k, tip[1]);
  await page.mouse.up();
  await waitForRuns(page, n + 1);
  await settle(page);
  const q = await page.evaluate(() => window.explorer.state.equilibrium_deg);
  assert.ok(q[0] !== 0 || q[1] !== 90, `θ₀ = ${q}`);
  assert.ok(q[1] > 90 && q[1] < 180, `θ₂ = ${q[1]} stays on its branch and bends further`);
  const x0 = await page.evaluate(() => window.explorer.run.reply.x0);
  assert.ok(x0[0] < 0.4 && Math.abs(x0[1] - 0.3) < 0.01, `X₀ = ${x0}`);

  // Push with the mouse: a drag of 0.05 m along -x is a 10 N pulse along -x.
  await page.check('#push'); // scrolls the page: measure the canvas again
  await page.locator('#workspace').scrollIntoViewIfNeeded();
  const from = await page.evaluate(() => window.explorer.toClient(...window.explorer.run.reply.x0));
  const scale = await page.evaluate(() => window.explorer.view.scale);
  const m = await runs(page);
  await page.mouse.move(from[0], from[1]);
  await page.mouse.down();
  await page.mouse.move(from[0] - 0.025 * scale, from[1]);
  await page.mouse.move(from[0] - 0.05 * scale, from[1]);
  await page.mouse.up();
  await waitForRuns(page, m + 1);
  await settle(page);
  const pulse = await page.evaluate(() => window.explorer.state.force[0]);
  assert.ok(Math.abs(pulse.amplitude - 10) < 0.3, `amplitude ${pulse.amplitude}`);
  assert.ok(pulse.direction[0] < -0.999, `direction ${pulse.direction}`);
  assert.equal(await page.inputValue('#pulse-0-amplitude'), String(pulse.amplitude));
  assert.deepEqual(errors, []);
  await context.close();
});

test('the figure downloads as SVG and PNG, and the link reopens the same view', async () => {
  const { page, context, errors } = await open();
  await page.fill('#pulse-0-amplitude', '25');
  await settle(page);
  const [svg] = await Promise.all([page.waitForEvent('download'), page.click('#download-svg')]);
  const svgPath = path.join(OUT, 'explorer-paths.svg');
  await svg.saveAs(svgPath);
  const text = fs.readFileSync(svgPath, 'utf8');
  assert.match(text, /^<svg xmlns="http:\/\/www.w3.org\/2000\/svg"/);
  assert.match(text, /stroke="rgb\(30,160,60\)"/, 'LDMM green');
  const [png] = await Promise.all([page.waitForEvent('download'), page.click('#download-png')]);
  const pngPath = path.join(OUT, 'explorer-paths.png');
  await png.saveAs(pngPath);
  assert.deepEqual([...fs.readFileSync(pngPath).subarray(0, 4)], [0x89, 0x50, 0x4e, 0x47]);
  // The address holds the state: a new page on it shows the same summary.
  const link = page.url();
  const shown = await page.textContent('#summary-json');
  const again = await context.newPage();
  await again.goto(link);
  await waitForRuns(again, 1);
  assert.equal(await again.inputValue('#pulse-0-amplitude'), '25');
  assert.equal(await again.textContent('#summary-json'), shown);
  assert.deepEqual(errors, []);
  await context.close();
});

test('D_x from a damping ratio: designed by the core, shown, and written into the scenario', async () => {
  const { page, context, errors } = await open();
  const n = await runs(page);
  await page.check('#use-zeta');
  await page.fill('#zeta', '0.7');
  await waitForRuns(page, n + 1);
  await settle(page);
  const shown = await pageSummary(page);
  const expected = 2 * 0.7 * Math.sqrt(10 * 100); // diagonal M_x, K_x: 2ζ√(mk) per axis
  assert.ok(Math.abs(shown.gains.damping[0][0] - expected) < 1e-9, JSON.stringify(shown.gains));
  assert.ok(Math.abs(shown.gains.damping[1][1] - expected) < 1e-9);
  assert.equal(await page.inputValue('#damping-xx'), String(Number(shown.gains.damping[0][0].toPrecision(6))));
  assert.equal(await page.isDisabled('#damping-xx'), true);
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#download-toml')]);
  const toml = path.join(OUT, 'explorer-zeta.toml');
  await download.saveAs(toml);
  const text = fs.readFileSync(toml, 'utf8');
  assert.match(text, /# D_x gives every mode of M_x, K_x the damping ratio ζ = 0\.7/);
  const out = path.join(OUT, 'simulate-zeta');
  execFileSync(BIN, ['simulate', toml, '--out', out], { stdio: 'pipe' });
  const cli = JSON.parse(fs.readFileSync(path.join(out, 'summary.json'), 'utf8'));
  assert.deepEqual(cli.gains.damping, shown.gains.damping, 'the file holds the designed D_x exactly');
  for (const [label, m] of Object.entries(cli.models)) {
    assert.equal(sci(shown.models[label].max_error_norm), sci(m.max_error_norm), label);
  }
  assert.deepEqual(errors, []);
  await context.close();
});

test('the closed loop: the button steps it in the core; LDMM\'s command stays on its CIC twin, SMM\'s does not', async () => {
  const { page, context, errors } = await open();
  await page.click('#loop-run');
  await page.waitForFunction(() => document.body.dataset.loop === 'done', null, { timeout: 60_000 });
  const rows = await page.$$eval('#loop-table tbody tr', (trs) => trs.map((tr) => ({
    model: tr.dataset.model,
    cycles: Number(tr.children[1].textContent),
    error: Number(tr.querySelector('.loop-error').textContent),
    failure: tr.children[5].textContent,
  })));
  assert.deepEqual(rows.map((r) => r.model), ['smm', 'cct', 'ldmm']);
  const by = Object.fromEntries(rows.map((r) => [r.model, r]));
  for (const r of rows) {
    assert.equal(r.cycles, 5000, r.model);
    assert.equal(r.failure, '—', r.model);
  }
  assert.ok(by.ldmm.error < 1e-6, `LDMM: ${by.ldmm.error}`);
  assert.ok(by.smm.error > 1e-6, `SMM: ${by.smm.error}`);
  // The same numbers as the core run directly in the page.
  const direct = await page.evaluate(async () => {
    const core = await import('./pkg/impmap_wasm.js');
    const engine = new core.LoopEngine();
    const reply = JSON.parse(engine.start(JSON.stringify(window.explorer.state), '{"method":"smm"}'));
    const w = reply.columns.length;
    const rows = engine.step(5000);
    let max = 0;
    for (let o = 0; o < rows.length; o += w) max = Math.max(max, Math.hypot(rows[o + 3] - rows[o + 5], rows[o + 4] - rows[o + 6]));
    engine.free();
    return max;
  });
  assert.equal(sci(direct), sci(by.smm.error));
  await page.screenshot({ path: path.join(OUT, 'closed-loop.png'), fullPage: true });
  assert.deepEqual(errors, []);
  await context.close();
});
