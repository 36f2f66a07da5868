// The impmap explorer page. Every number it shows comes from the Rust core compiled to
// WebAssembly (crates/impmap-wasm): the runs and their summaries from two workers; the arm's
// geometry (its points, the pose for a dragged tip), the check of a state from a link and the
// scenario TOML from the same module on this thread. This file reads the controls, keeps the
// state in the URL and draws.
import init, * as core from './pkg/impmap_wasm.js';

// Model colours and strokes of the command line's figures (crates/impmap-app/src/plots.rs).
const MODELS = [
  { key: 'smm', label: 'SMM', color: 'rgb(31,100,200)', dash: [] },
  { key: 'cct', label: 'CCT', color: 'rgb(214,39,40)', dash: [] },
  { key: 'ldmm', label: 'LDMM', color: 'rgb(30,160,60)', dash: [7, 5] },
];
const CIC = { label: 'CIC', color: 'rgb(0,0,0)', width: 3 };
const ARM_COLOR = 'rgb(204,204,212)';
const SHAPES = ['sin2', 'constant', 'ramp', 'trapezoid'];
const PUSH_N_PER_M = 200; // "push with the mouse": 20 N per 0.1 m of drag

const $ = (id) => document.getElementById(id);
const page = {
  state: null, // the explorer's state (crates/impmap-wasm/src/state.rs)
  run: null, // the last successful run: reply + columns
  index: 0, // animation sample
  playing: false,
  requested: 0, // id of the last run requested
  inFlight: false,
  pending: null,
  changedAt: null, // performance.now() of the control change the next reply answers
  firstShownMs: null, // when its first result (preview or full) was drawn, after the change
  drag: null,
  view: null, // frozen workspace view while dragging
  zoom: 'paths',
};
window.explorer = page; // for tests and the curious

// ---------------------------------------------------------------------------------------------
// Numbers as the command line prints them

/// Rust's `{:.3e}`: `3.646e-2`, `1.000e0`.
export function sci(v) {
  if (v === null || v === undefined || !Number.isFinite(v)) return '—';
  return v.toExponential(3).replace('e+', 'e');
}
const fixed4 = (v) => (Number.isFinite(v) ? v.toFixed(4) : '—');

// ---------------------------------------------------------------------------------------------
// State <-> controls

function num(id, label) {
  const el = $(id);
  const v = Number.parseFloat(el.value);
  if (!Number.isFinite(v)) throw { field: id, message: `${label}: enter a number`, control: id };
  return v;
}

function pulseRow(i, p) {
  const div = document.createElement('fieldset');
  div.className = 'pulse';
  div.dataset.index = i;
  const angle = Math.atan2(p.direction[1], p.direction[0]) * 180 / Math.PI;
  div.innerHTML = `
    <legend>Pulse ${i + 1}</legend>
    <label for="pulse-${i}-shape">shape</label>
    <select id="pulse-${i}-shape">${SHAPES.map((s) => `<option value="${s}"${s === p.shape ? ' selected' : ''}>${s}</option>`).join('')}</select>
    <label for="pulse-${i}-amplitude">amplitude [N]</label>
    <div class="slider"><input id="pulse-${i}-amplitude-range" type="range" min="0" max="100" step="0.5" value="${p.amplitude}" aria-label="pulse ${i + 1} amplitude [N] slider"><input id="pulse-${i}-amplitude" type="number" step="any" value="${p.amplitude}"></div>
    <label for="pulse-${i}-angle">direction [deg from +x]</label>
    <div class="slider"><input id="pulse-${i}-angle-range" type="range" min="-180" max="180" step="1" value="${round(angle, 6)}" aria-label="pulse ${i + 1} direction [deg] slider"><input id="pulse-${i}-angle" type="number" step="any" value="${round(angle, 6)}"></div>
    <label for="pulse-${i}-start">start [s]</label>
    <input id="pulse-${i}-start" type="number" step="any" value="${p.start}">
    <label for="pulse-${i}-duration">length [s]</label>
    <input id="pulse-${i}-duration" type="number" step="any" min="0" value="${p.duration}">
    <label for="pulse-${i}-rise">rise [s] (trapezoid)</label>
    <input id="pulse-${i}-rise" type="number" step="any" min="0" value="${p.rise ?? Math.min(1, p.duration / 4)}">
    <button type="button" class="remove" data-remove="${i}" aria-label="Remove pulse ${i + 1}">Remove</button>`;
  div.dataset.direction = JSON.stringify(p.direction);
  div.dataset.angle = String(round(angle, 6));
  return div;
}

const round = (x, d) => Math.round(x * 10 ** d) / 10 ** d;

/// The direction of `deg`: exact for multiples of 90°, so the canonical pulses stay [0, -1]
/// and [-1, 0] (the direction is normalised by the core either way).
function directionOf(deg) {
  const k = deg / 90;
  if (Number.isInteger(k)) return [[1, 0], [0, 1], [-1, 0], [0, -1]][((k % 4) + 4) % 4];
  const r = deg * Math.PI / 180;
  return [Math.cos(r), Math.sin(r)];
}

/// Puts pulse `i`'s amplitude and direction into its existing controls (no re-layout, so a
/// drag on the canvas does not move the page under the pointer).
function setPulseControls(i, p) {
  const angle = round(Math.atan2(p.direction[1], p.direction[0]) * 180 / Math.PI, 6);
  for (const id of [`pulse-${i}-amplitude`, `pulse-${i}-amplitude-range`]) $(id).value = p.amplitude;
  for (const id of [`pulse-${i}-angle`, `pulse-${i}-angle-range`]) $(id).value = angle;
  const div = $('pulses').querySelector(`.pulse[data-index="${i}"]`);
  div.dataset.direction = JSON.stringify(p.direction);
  div.dataset.angle = String(angle);
}

function toControls(s) {
  $('robot-kind').value = s.robot.kind;
  const ls = s.robot.link_lengths ?? [0.4, 0.3];
  $('l1').value = ls[0];
  $('l2').value = ls[1];
  const fum = s.robot.kind === 'fum-scara';
  $('l1').disabled = fum;
  $('l2').disabled = fum;
  for (const k of [0, 1]) {
    $(`q${k + 1}`).value = s.equilibrium_deg[k];
    $(`q${k + 1}-range`).value = s.equilibrium_deg[k];
  }
  for (const g of ['mass', 'damping', 'stiffness']) {
    $(`${g}-xx`).value = s.gains[g][0][0];
    $(`${g}-xy`).value = s.gains[g][0][1];
    $(`${g}-yy`).value = s.gains[g][1][1];
  }
  const z = s.gains.damping_ratio;
  $('use-zeta').checked = z !== null && z !== undefined;
  if ($('use-zeta').checked) $('zeta').value = z;
  $('zeta').disabled = !$('use-zeta').checked;
  for (const k of ['xx', 'xy', 'yy']) $(`damping-${k}`).disabled = $('use-zeta').checked;
  const box = $('pulses');
  box.replaceChildren(...s.force.map((p, i) => pulseRow(i, p)));
  $('add-pulse').disabled = s.force.length >= 8;
  $('solver').value = s.solver;
  $('step').value = s.step;
  $('end-time').value = s.end_time;
  $('threshold').value = s.singularity_threshold;
}

function fromControls() {
  const kind = $('robot-kind').value;
  const sym = (g, label) => {
    const xy = num(`${g}-xy`, `${label} xy`);
    return [[num(`${g}-xx`, `${label} xx`), xy], [xy, num(`${g}-yy`, `${label} yy`)]];
  };
  const useZeta = $('use-zeta').checked;
  const force = [...$('pulses').querySelectorAll('.pulse')].map((div, i) => {
    const angle = num(`pulse-${i}-angle`, `pulse ${i + 1} direction`);
    // Keep the exact direction the state had unless the angle was changed.
    const direction = String(angle) === div.dataset.angle ? JSON.parse(div.dataset.direction) : directionOf(angle);
    const shape = $(`pulse-${i}-shape`).value;
    return {
      shape,
      start: num(`pulse-${i}-start`, `pulse ${i + 1} start`),
      duration: num(`pulse-${i}-duration`, `pulse ${i + 1} length`),
      amplitude: num(`pulse-${i}-amplitude`, `pulse ${i + 1} amplitude`),
      direction,
      rise: shape === 'trapezoid' ? num(`pulse-${i}-rise`, `pulse ${i + 1} rise`) : null,
    };
  });
  return {
    robot: { kind, link_lengths: kind === 'planar-2r' ? [num('l1', 'l₁'), num('l2', 'l₂')] : null },
    equilibrium_deg: [num('q1', 'θ₁'), num('q2', 'θ₂')],
    gains: {
      mass: sym('mass', 'M_x'),
      damping: useZeta ? page.state.gains.damping : sym('damping', 'D_x'),
      stiffness: sym('stiffness', 'K_x'),
      damping_ratio: useZeta ? num('zeta', 'ζ') : null,
    },
    force,
    solver: $('solver').value,
    step: num('step', 'step h'),
    end_time: num('end-time', 'end time'),
    singularity_threshold: num('threshold', 'singularity threshold'),
  };
}

// Which controls an error on a state field points at.
function controlsOf(field) {
  if (field.startsWith('gains.damping_ratio')) return ['zeta'];
  let m = field.match(/^gains\.(mass|damping|stiffness)/);
  if (m) return ['xx', 'xy', 'yy'].map((k) => `${m[1]}-${k}`);
  m = field.match(/^force\[(\d+)\]\.(\w+)/);
  if (m) return [`pulse-${m[1]}-${m[2] === 'direction' ? 'angle' : m[2]}`];
  return {
    'robot.link_lengths': ['l1', 'l2'], 'robot.kind': ['robot-kind'], equilibrium_deg: ['q1', 'q2'],
    solver: ['solver'], step: ['step'], end_time: ['end-time'], singularity_threshold: ['threshold'],
  }[field] ?? (document.getElementById(field) ? [field] : []);
}

function showMessage(text, controls = []) {
  document.querySelectorAll('[aria-invalid="true"]').forEach((el) => el.removeAttribute('aria-invalid'));
  const box = $('message');
  if (!text) {
    box.hidden = true;
    box.textContent = '';
    return;
  }
  box.hidden = false;
  box.textContent = text;
  for (const id of controls) $(id)?.setAttribute('aria-invalid', 'true');
}

// ---------------------------------------------------------------------------------------------
// URL

function stateToHash(s) {
  return `#state=${encodeURIComponent(JSON.stringify(s))}`;
}

/// The state in the URL: `{state}`, `{error}` when the URL has one that cannot be used, or `{}`.
function stateFromUrl() {
  const hash = location.hash;
  if (!hash || hash === '#') return {};
  const m = hash.match(/^#state=(.*)$/s);
  if (!m) return { error: 'the address has no “#state=…” part the explorer can read' };
  let text;
  try {
    text = decodeURIComponent(m[1]);
  } catch (e) {
    return { error: `its state is not valid percent-encoding (${e.message})` };
  }
  let s;
  try {
    s = JSON.parse(text);
  } catch (e) {
    return { error: `its state is not valid JSON (${e.message})` };
  }
  const check = JSON.parse(core.check_state(JSON.stringify(s)));
  if (!check.ok) return { error: `\`${check.field}\`: ${check.message}` };
  return { state: s };
}

// ---------------------------------------------------------------------------------------------
// Running

// Two workers: one runs the state as given (the result the summary shows), the other, for a
// long run, the same state with a 10× coarser step (a preview, drawn within a few tens of
// milliseconds while the full run is still going). Each keeps only the latest state waiting.
const PREVIEW_FACTOR = 10;
const PREVIEW_MIN_STEPS = 40_000;

function lane(kind) {
  const w = new Worker(new URL('./explorer-worker.js', import.meta.url), { type: 'module' });
  const l = { kind, worker: w, inFlight: false, pending: null };
  w.onmessage = (event) => onReply(l, event.data);
  return l;
}
const lanes = { full: lane('full'), preview: lane('preview') };

/// The preview of `state`: its step ×10, or null when the run is short anyway.
function previewOf(state) {
  if (!(state.step > 0) || state.end_time / state.step < PREVIEW_MIN_STEPS) return null;
  return { ...state, step: state.step * PREVIEW_FACTOR };
}

function post(l, job) {
  if (l.inFlight) {
    l.pending = job;
    return;
  }
  l.inFlight = true;
  l.worker.postMessage({ id: job.id, state: JSON.stringify(job.state) });
}

function request(state) {
  page.state = state;
  history.replaceState(null, '', stateToHash(state));
  page.requested += 1;
  const id = page.requested;
  page.shownFor = null; // which request's result is on screen: { id, kind }
  $('status').textContent = 'Running…';
  post(lanes.full, { id, state });
  const preview = previewOf(state);
  if (preview) post(lanes.preview, { id, state: preview });
  page.inFlight = true;
}

function onReply(l, { id, reply, runMs, data }) {
  l.inFlight = false;
  if (l.pending) {
    const job = l.pending;
    l.pending = null;
    post(l, job);
  }
  page.inFlight = lanes.full.inFlight;
  page.pending = lanes.full.pending;
  const current = id === page.requested;
  if (l.kind === 'preview') {
    // A preview is drawn only while the full run of the same state is still out.
    if (!current || !reply.ok || page.shownFor?.id === id) return;
    show(reply, data, runMs, 'preview');
    page.shownFor = { id, kind: 'preview' };
    return;
  }
  if (!current) return; // superseded: a newer state is on its way
  if (!reply.ok) {
    showMessage(
      `Not run — \`${reply.field}\`: ${reply.message}. The figures and the summary still show the previous result.`,
      controlsOf(reply.field),
    );
    if (page.previewShown) {
      // Put the last full result back in place of a preview of the invalid state.
      show(page.lastFull.reply, null, page.lastFull.runMs, 'full', page.lastFull.columns);
    }
    $('status').textContent = page.run ? 'Showing the previous result.' : 'No result yet.';
    document.body.dataset.lastReply = 'error';
    page.changedAt = null;
    return;
  }
  const preview = page.run?.kind === 'preview' && page.shownFor?.id === id ? page.run : null;
  show(reply, data, runMs, 'full');
  page.shownFor = { id, kind: 'full' };
  const s = reply.summary;
  let accuracy = '';
  if (preview) {
    // How far the coarse preview was from this run: the largest difference of any position.
    let worst = 0;
    const c = page.run.columns;
    if (preview.reply.samples === reply.samples) {
      for (const name of ['cic_x', 'cic_y', ...MODELS.flatMap((m) => [`${m.key}_x`, `${m.key}_y`])]) {
        const a = preview.columns[name];
        const b = c[name];
        for (let k = 0; k < b.length; k += 1) {
          const d = Math.abs(a[k] - b[k]);
          if (d > worst) worst = d;
        }
      }
      accuracy = ` The preview at h = ${preview.reply.summary.step} s (${preview.runMs.toFixed(0)} ms) was within ${sci(worst)} m of it.`;
      document.body.dataset.previewError = String(worst);
    }
  }
  const fullMs = page.changedAt === null ? null : performance.now() - page.changedAt;
  $('status').textContent = `${s.steps.toLocaleString('en')} steps of ${s.solver} with h = ${s.step} s in ${runMs.toFixed(0)} ms`
    + (fullMs === null ? '' : `; shown ${fullMs.toFixed(0)} ms after the change`
      + (page.firstShownMs !== null && preview ? ` (its preview after ${page.firstShownMs.toFixed(0)} ms)` : ''))
    + `.${accuracy}`
    + (reply.warnings.length ? ` Warning: ${reply.warnings.join('; ')}.` : '');
  document.body.dataset.runs = String(Number(document.body.dataset.runs ?? 0) + 1);
  document.body.dataset.lastReply = 'ok';
  document.body.dataset.runMs = runMs.toFixed(1);
  if (fullMs !== null) {
    document.body.dataset.fullMs = fullMs.toFixed(1);
    document.body.dataset.updateMs = (preview && page.firstShownMs !== null ? page.firstShownMs : fullMs).toFixed(1);
  }
  page.changedAt = null;
  page.firstShownMs = null;
}

/// Puts a result on the page: `kind` is 'full' (the state as given) or 'preview'.
function show(reply, data, runMs, kind, columnsGiven = null) {
  if (kind === 'full') showMessage('');
  let columns = columnsGiven;
  if (!columns) {
    columns = {};
    reply.columns.forEach((name, k) => {
      columns[name] = data.subarray(k * reply.samples, (k + 1) * reply.samples);
    });
  }
  const keepFraction = page.run ? page.index / Math.max(1, page.run.reply.samples - 1) : 1;
  page.run = { reply, columns, runMs, kind };
  if (kind === 'full') {
    page.lastFull = page.run;
    if (page.state.gains.damping_ratio !== null && page.state.gains.damping_ratio !== undefined) {
      // Show the D_x the core designed for the ratio in the (disabled) damping boxes.
      const d = reply.summary.gains.damping;
      $('damping-xx').value = Number(d[0][0].toPrecision(6));
      $('damping-xy').value = Number(d[0][1].toPrecision(6));
      $('damping-yy').value = Number(d[1][1].toPrecision(6));
    }
  }
  page.previewShown = kind === 'preview';
  const n = reply.samples;
  $('time').max = String(n - 1);
  page.index = page.playing ? Math.round(keepFraction * (n - 1)) : n - 1;
  $('time').value = String(page.index);
  if (!page.drag) page.view = null;
  renderAll();
  document.body.classList.toggle('preview', kind === 'preview');
  if (kind === 'preview') {
    document.body.dataset.previews = String(Number(document.body.dataset.previews ?? 0) + 1);
    $('status').textContent = `Preview at h = ${reply.summary.step} s (${runMs.toFixed(0)} ms); the run at h = ${page.state.step} s follows…`;
  }
  if (page.changedAt !== null && (page.firstShownMs ?? null) === null) page.firstShownMs = performance.now() - page.changedAt;
}

function onControlChange() {
  let s;
  try {
    s = fromControls();
  } catch (e) {
    showMessage(`Not run — ${e.message}. The figures and the summary still show the previous result.`, [e.control]);
    return;
  }
  page.changedAt = performance.now();
  request(s);
}

// ---------------------------------------------------------------------------------------------
// Drawing: one set of primitives, on a canvas or into an SVG document

class CanvasBackend {
  constructor(canvas) {
    const ratio = window.devicePixelRatio || 1;
    if (!canvas.dataset.aspect) canvas.dataset.aspect = String(canvas.height / canvas.width);
    const w = canvas.clientWidth || canvas.width;
    // Narrow screens stack the panels: the figure grows taller.
    const aspect = Number(canvas.dataset.aspect) * (w < 600 ? Number(canvas.dataset.narrow ?? 1) : 1);
    this.w = w;
    this.h = Math.round(w * aspect);
    canvas.width = Math.round(w * ratio);
    canvas.height = Math.round(this.h * ratio);
    canvas.style.height = `${this.h}px`;
    this.ctx = canvas.getContext('2d');
    this.ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    this.ctx.fillStyle = '#fff';
    this.ctx.fillRect(0, 0, w, this.h);
  }
  polyline(pts, { color = '#000', width = 1, dash = [] } = {}) {
    const c = this.ctx;
    c.save();
    c.strokeStyle = color;
    c.lineWidth = width;
    c.setLineDash(dash);
    c.lineJoin = 'round';
    c.lineCap = 'round';
    c.beginPath();
    let pen = false;
    for (const [x, y] of pts) {
      if (!Number.isFinite(x) || !Number.isFinite(y)) { pen = false; continue; }
      if (pen) c.lineTo(x, y); else c.moveTo(x, y);
      pen = true;
    }
    c.stroke();
    c.restore();
  }
  circle(x, y, r, { fill = null, stroke = null, width = 1 } = {}) {
    const c = this.ctx;
    c.beginPath();
    c.arc(x, y, r, 0, 2 * Math.PI);
    if (fill) { c.fillStyle = fill; c.fill(); }
    if (stroke) { c.strokeStyle = stroke; c.lineWidth = width; c.stroke(); }
  }
  text(x, y, s, { size = 12, color = '#222', align = 'left', baseline = 'alphabetic', rotate = 0, bold = false } = {}) {
    const c = this.ctx;
    c.save();
    c.fillStyle = color;
    c.font = `${bold ? 'bold ' : ''}${size}px system-ui, sans-serif`;
    c.textAlign = align;
    c.textBaseline = baseline;
    c.translate(x, y);
    c.rotate(rotate);
    c.fillText(s, 0, 0);
    c.restore();
  }
  clip(x, y, w, h, f) {
    const c = this.ctx;
    c.save();
    c.beginPath();
    c.rect(x, y, w, h);
    c.clip();
    f();
    c.restore();
  }
}

class SvgBackend {
  constructor(w, h) {
    this.w = w;
    this.h = h;
    this.parts = [`<rect width="${w}" height="${h}" fill="#fff"/>`];
    this.clips = 0;
  }
  polyline(pts, { color = '#000', width = 1, dash = [] } = {}) {
    let d = '';
    let pen = false;
    for (const [x, y] of pts) {
      if (!Number.isFinite(x) || !Number.isFinite(y)) { pen = false; continue; }
      d += `${pen ? 'L' : 'M'}${x.toFixed(2)} ${y.toFixed(2)}`;
      pen = true;
    }
    if (d) this.parts.push(`<path d="${d}" fill="none" stroke="${color}" stroke-width="${width}" stroke-linejoin="round" stroke-linecap="round"${dash.length ? ` stroke-dasharray="${dash.join(' ')}"` : ''}/>`);
  }
  circle(x, y, r, { fill = null, stroke = null, width = 1 } = {}) {
    this.parts.push(`<circle cx="${x.toFixed(2)}" cy="${y.toFixed(2)}" r="${r}" fill="${fill ?? 'none'}"${stroke ? ` stroke="${stroke}" stroke-width="${width}"` : ''}/>`);
  }
  text(x, y, s, { size = 12, color = '#222', align = 'left', baseline = 'alphabetic', rotate = 0, bold = false } = {}) {
    const anchor = { left: 'start', center: 'middle', right: 'end' }[align];
    const dy = { middle: '0.35em', top: '0.8em', alphabetic: '0' }[baseline] ?? '0';
    const esc = s.replace(/&/g, '&amp;').replace(/</g, '&lt;');
    const rot = rotate ? ` transform="rotate(${rotate * 180 / Math.PI} ${x} ${y})"` : '';
    this.parts.push(`<text x="${x}" y="${y}" dy="${dy}" font-family="sans-serif" font-size="${size}"${bold ? ' font-weight="bold"' : ''} fill="${color}" text-anchor="${anchor}"${rot}>${esc}</text>`);
  }
  clip(x, y, w, h, f) {
    const id = `c${this.clips++}`;
    this.parts.push(`<clipPath id="${id}"><rect x="${x}" y="${y}" width="${w}" height="${h}"/></clipPath><g clip-path="url(#${id})">`);
    f();
    this.parts.push('</g>');
  }
  toString() {
    return `<svg xmlns="http://www.w3.org/2000/svg" width="${this.w}" height="${this.h}" viewBox="0 0 ${this.w} ${this.h}">${this.parts.join('')}</svg>\n`;
  }
}

/// Nice tick values over [lo, hi].
function ticks(lo, hi, count = 5) {
  if (!(hi > lo)) return [lo];
  const span = hi - lo;
  const step0 = span / count;
  const mag = 10 ** Math.floor(Math.log10(step0));
  const step = [1, 2, 5, 10].map((k) => k * mag).find((s) => s >= step0) ?? 10 * mag;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-12 * span; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

const tickLabel = (v) => {
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e4)) return v.toExponential(0).replace('e+', 'e');
  return String(Number(v.toPrecision(6)));
};

function extent(arrays, log = false) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const a of arrays) {
    for (const v of a) {
      if (!Number.isFinite(v) || (log && v <= 0)) continue;
      if (v < lo) lo = v;
      if (v > hi) hi = v;
    }
  }
  if (!Number.isFinite(lo)) return log ? [1e-16, 1] : [-1, 1];
  if (log) return [Math.max(lo, 1e-17), Math.max(hi, lo * 10)];
  if (hi - lo < 1e-12 * Math.max(1, Math.abs(hi))) {
    const pad = Math.max(Math.abs(hi) * 0.05, 1e-9);
    return [lo - pad, hi + pad];
  }
  const pad = (hi - lo) * 0.06;
  return [lo - pad, hi + pad];
}

/// One panel of lines over time: `lines` = [{ys, color, width, dash}], markers = [{t, color}].
function panel(b, box, t, lines, { title, ylabel, log = false, cursor = null, markers = [] }) {
  const { x, y, w, h } = box;
  const [t0, t1] = [t[0], t[t.length - 1]];
  const tr = (v) => (log ? Math.log10(v) : v);
  let [lo, hi] = extent(lines.map((l) => l.ys), log);
  if (log) { lo = Math.floor(Math.log10(lo)); hi = Math.ceil(Math.log10(hi)); }
  const px = (tt) => x + ((tt - t0) / (t1 - t0 || 1)) * w;
  const py = (v) => y + h - ((tr(v) - lo) / (hi - lo || 1)) * h;
  b.polyline([[x, y], [x, y + h], [x + w, y + h]], { color: '#888' });
  const yt = log ? Array.from({ length: hi - lo + 1 }, (_, k) => lo + k).filter((_, k, a) => a.length < 7 || k % 2 === 0) : ticks(lo, hi, 4);
  for (const v of yt) {
    const yy = log ? y + h - ((v - lo) / (hi - lo || 1)) * h : py(v);
    b.polyline([[x, yy], [x + w, yy]], { color: '#eee' });
    b.text(x - 4, yy, log ? `1e${v}` : tickLabel(v), { size: 10, align: 'right', baseline: 'middle', color: '#555' });
  }
  for (const v of ticks(t0, t1, 5)) {
    b.polyline([[px(v), y + h], [px(v), y + h + 3]], { color: '#888' });
    b.text(px(v), y + h + 5, tickLabel(v), { size: 10, align: 'center', baseline: 'top', color: '#555' });
  }
  b.text(x, y - 6, title, { size: 12, bold: true });
  if (ylabel) b.text(x + w, y - 6, ylabel, { size: 10, align: 'right', color: '#555' });
  b.clip(x, y, w, h, () => {
    for (const l of lines) {
      const pts = [];
      const stride = Math.max(1, Math.floor(l.ys.length / Math.max(200, w * 2)));
      for (let i = 0; i < l.ys.length; i += stride) {
        const v = l.ys[i];
        pts.push([px(t[i]), log && !(v > 0) ? (v === 0 ? y + h + 10 : NaN) : py(v)]);
      }
      b.polyline(pts, l);
    }
    for (const m of markers) b.polyline([[px(m.t), y], [px(m.t), y + h]], { color: m.color, width: 1.5, dash: [2, 3] });
    if (cursor !== null) b.polyline([[px(cursor), y], [px(cursor), y + h]], { color: '#666', width: 1 });
  });
}

function failureMarkers() {
  const out = [];
  for (const m of MODELS) {
    const f = page.run.reply.summary.models[m.label]?.failure;
    if (f) out.push({ t: f.time, color: m.color, label: `${m.label} stops at t = ${f.time.toFixed(3)} s` });
  }
  return out;
}

/// The workspace: the arm at θ₀ (light), the paths, the arm of every model at the current
/// time, the force there, failures as crosses.
function drawWorkspace(b) {
  const { reply, columns: c } = page.run;
  const i = page.index;
  const W = b.w;
  const H = b.h;
  const pad = 28;
  if (!page.view) {
    let xs = [...c.cic_x];
    let ys = [...c.cic_y];
    for (const m of MODELS) { xs = xs.concat([...c[`${m.key}_x`]]); ys = ys.concat([...c[`${m.key}_y`]]); }
    if (page.zoom === 'arm') {
      const r = reply.reach[0];
      xs = [-r, r];
      ys = [-r, r];
    } else {
      xs.push(reply.x0[0]);
      ys.push(reply.x0[1]);
    }
    const [x0, x1] = extent([xs]);
    const [y0, y1] = extent([ys]);
    const span = Math.max(x1 - x0, y1 - y0, 1e-3) * 1.1;
    page.view = { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, scale: Math.min(W - 2 * pad, H - 2 * pad) / span };
  }
  const v = page.view;
  const px = (x) => W / 2 + (x - v.cx) * v.scale;
  const py = (y) => H / 2 - (y - v.cy) * v.scale;
  page.toWorld = (sx, sy) => [(sx - W / 2) / v.scale + v.cx, -(sy - H / 2) / v.scale + v.cy];
  page.toScreen = (x, y) => [px(x), py(y)];
  // Grid in metres.
  const xt = ticks(v.cx - W / 2 / v.scale, v.cx + W / 2 / v.scale, 6);
  const yt = ticks(v.cy - H / 2 / v.scale, v.cy + H / 2 / v.scale, 6);
  for (const x of xt) { b.polyline([[px(x), 0], [px(x), H]], { color: '#eee' }); b.text(px(x), H - 4, tickLabel(x), { size: 10, align: 'center', color: '#666' }); }
  for (const y of yt) { b.polyline([[0, py(y)], [W, py(y)]], { color: '#eee' }); b.text(4, py(y) - 2, tickLabel(y), { size: 10, color: '#666' }); }
  b.text(W - 6, 14, 'x, y [m], base frame', { size: 11, align: 'right', color: '#555' });
  // Workspace boundary.
  const circle = (r) => Array.from({ length: 241 }, (_, k) => [px(r * Math.cos(k * Math.PI / 120)), py(r * Math.sin(k * Math.PI / 120))]);
  b.polyline(circle(reply.reach[0]), { color: 'rgb(150,150,150)', dash: [4, 4] });
  if (reply.reach[1] > 0) b.polyline(circle(reply.reach[1]), { color: 'rgb(150,150,150)', dash: [4, 4] });
  // Arm at θ₀.
  const arm0 = (page.dragArm ?? reply.arm0).map(([x, y]) => [px(x), py(y)]);
  b.polyline(arm0, { color: ARM_COLOR, width: 8 });
  for (const [x, y] of arm0) b.circle(x, y, 5, { fill: ARM_COLOR });
  b.circle(arm0[2][0], arm0[2][1], 9, { stroke: 'rgb(120,120,135)', width: 1.5 });
  // Paths.
  const path = (xs, ys) => Array.from(xs, (x, k) => [px(x), py(ys[k])]);
  b.polyline(path(c.cic_x, c.cic_y), { color: CIC.color, width: CIC.width });
  for (const m of MODELS) b.polyline(path(c[`${m.key}_x`], c[`${m.key}_y`]), { color: m.color, width: 2, dash: m.dash });
  // Arms at the current time.
  for (const m of MODELS) {
    const pts = [[0, 0], [c[`${m.key}_elbow_x`][i], c[`${m.key}_elbow_y`][i]], [c[`${m.key}_x`][i], c[`${m.key}_y`][i]]];
    if (!pts.every(([x, y]) => Number.isFinite(x) && Number.isFinite(y))) continue;
    b.polyline(pts.map(([x, y]) => [px(x), py(y)]), { color: m.color, width: 1.5, dash: m.dash });
    b.circle(px(pts[2][0]), py(pts[2][1]), 4, { fill: m.color });
  }
  if (Number.isFinite(c.cic_x[i])) b.circle(px(c.cic_x[i]), py(c.cic_y[i]), 5, { stroke: '#000', width: 2 });
  // Force at the current time, drawn from the CIC point (0.1 m per 20 N).
  const fx = c.Fx[i];
  const fy = c.Fy[i];
  const fn = Math.hypot(fx, fy);
  if (fn > 1e-9 && Number.isFinite(c.cic_x[i])) {
    const ax = c.cic_x[i];
    const ay = c.cic_y[i];
    const bx = ax + fx / PUSH_N_PER_M;
    const by = ay + fy / PUSH_N_PER_M;
    b.polyline([[px(ax), py(ay)], [px(bx), py(by)]], { color: 'rgb(230,120,20)', width: 2.5 });
    const ang = Math.atan2(py(by) - py(ay), px(bx) - px(ax));
    const head = (s) => [px(bx) - 10 * Math.cos(ang + s), py(by) - 10 * Math.sin(ang + s)];
    b.polyline([head(0.45), [px(bx), py(by)], head(-0.45)], { color: 'rgb(230,120,20)', width: 2.5 });
    b.text(px(bx) + 6, py(by), `F = ${fn.toFixed(1)} N`, { size: 11, color: 'rgb(160,80,10)' });
  }
  // Failures where they happened (labels stacked, so coincident stops stay readable).
  let stops = 0;
  for (const m of MODELS) {
    const f = reply.summary.models[m.label]?.failure;
    if (!f) continue;
    const xs = c[`${m.key}_x`];
    let k = xs.length - 1;
    while (k > 0 && !Number.isFinite(xs[k])) k -= 1;
    const [sx, sy] = [px(xs[k]), py(c[`${m.key}_y`][k])];
    b.polyline([[sx - 7, sy - 7], [sx + 7, sy + 7]], { color: m.color, width: 3 });
    b.polyline([[sx - 7, sy + 7], [sx + 7, sy - 7]], { color: m.color, width: 3 });
    b.text(sx + 10, sy - 8 + 16 * stops, `${m.label} stops at t = ${f.time.toFixed(3)} s`, { size: 12, color: m.color, bold: true });
    stops += 1;
  }
  // Push-with-the-mouse drag.
  if (page.drag?.kind === 'push' && page.drag.to) {
    const [a, z] = [page.drag.from, page.drag.to];
    b.polyline([[px(a[0]), py(a[1])], [px(z[0]), py(z[1])]], { color: 'rgb(230,120,20)', width: 2, dash: [3, 3] });
  }
  b.text(8, 16, `t = ${c.t[i].toFixed(2)} s`, { size: 13, bold: true });
}

function drawTimePlots(b) {
  const { columns: c } = page.run;
  const t = c.t;
  const cur = t[page.index];
  const markers = failureMarkers();
  const narrow = b.w < 600;
  const gap = 56;
  const left = 62;
  const boxes = narrow
    ? [0, 1, 2].map((k) => ({ x: left, y: 26 + k * (b.h / 3), w: b.w - left - 12, h: b.h / 3 - gap }))
    : [
      { x: left, y: 26, w: b.w / 2 - left - 20, h: b.h / 2 - gap },
      { x: b.w / 2 + left - 10, y: 26, w: b.w / 2 - left - 2, h: b.h / 2 - gap },
      { x: left, y: b.h / 2 + 30, w: b.w - left - 12, h: b.h / 2 - gap },
    ];
  const lines = (suffix) => [
    { ys: c[`cic_${suffix}`], color: CIC.color, width: CIC.width },
    ...MODELS.map((m) => ({ ys: c[`${m.key}_${suffix}`], color: m.color, width: 2, dash: m.dash })),
  ];
  panel(b, boxes[0], t, lines('x'), { title: 'x(t)', ylabel: '[m]', cursor: cur, markers });
  panel(b, boxes[1], t, lines('y'), { title: 'y(t)', ylabel: '[m]', cursor: cur, markers });
  const norms = MODELS.map((m) => {
    const ex = c[`${m.key}_ex`];
    const ey = c[`${m.key}_ey`];
    return { ys: Float64Array.from(ex, (v, k) => Math.hypot(v, ey[k])), color: m.color, width: 2, dash: m.dash };
  });
  panel(b, boxes[2], t, norms, { title: 'error against CIC ‖X − X_CIC‖ (log scale)', ylabel: '[m]; t [s]', log: true, cursor: cur, markers });
}

function drawMatrices(b) {
  const { columns: c } = page.run;
  const t = c.t;
  const cur = t[page.index];
  const kinds = [['K', 'K_θ', 'N·m/rad; LDMM N'], ['D', 'D_θ', 'N·m·s/rad'], ['M', 'M_θ', 'kg·m²']];
  const els = ['11', '12', '21', '22'];
  const narrow = b.w < 600;
  const cols = narrow ? 2 : 4;
  const rows = (kinds.length * els.length) / cols;
  const cw = b.w / cols;
  const rh = b.h / rows;
  const markers = failureMarkers();
  let k = 0;
  for (const [kind, name, unit] of kinds) {
    for (const e of els) {
      const col = k % cols;
      const row = Math.floor(k / cols);
      const box = { x: col * cw + 58, y: row * rh + 24, w: cw - 70, h: rh - 50 };
      const lines = MODELS.map((m) => ({ ys: c[`${m.key}_${kind}${e}`], color: m.color, width: 1.8, dash: m.dash }));
      panel(b, box, t, lines, { title: `${name} ${e}`, ylabel: e === '11' ? unit : '', cursor: cur, markers });
      k += 1;
    }
  }
}

function renderSummary() {
  const s = page.run.reply.summary;
  const body = $('summary').tBodies[0];
  body.replaceChildren(...MODELS.map((m) => {
    const r = s.models[m.label];
    const tr = document.createElement('tr');
    tr.dataset.model = m.label;
    const cells = [
      `<th scope="row"><span class="swatch s-${m.key}"></span>${m.label}</th>`,
      ...['max_error_norm', 'max_error_x', 'max_error_y', 'final_error_norm'].map((k) => `<td data-key="${k}">${sci(r[k])}</td>`),
      `<td data-key="min_singularity_measure">${fixed4(r.min_singularity_measure)}</td>`,
      `<td data-key="failure">${r.failure ? `stopped at t = ${r.failure.time.toFixed(4)} s: ${escapeHtml(r.failure.reason)}` : '—'}</td>`,
    ];
    tr.innerHTML = cells.join('');
    return tr;
  }));
  $('cic-line').textContent = `CIC peak displacement max ‖X − X0‖ = ${sci(s.cic.peak_displacement)} m`
    + (s.cic.failure ? ` (CIC failed at t = ${s.cic.failure.time.toFixed(4)} s: ${s.cic.failure.reason})` : '')
    + `; ${s.steps.toLocaleString('en')} steps, ${s.samples} samples every ${s.output_interval} s.`;
  $('summary-json').textContent = JSON.stringify(s, null, 2);
}

const escapeHtml = (s) => s.replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;');

function renderMatrixNow() {
  const { columns: c } = page.run;
  const i = page.index;
  const fmt = (v) => (Number.isFinite(v) ? Number(v.toPrecision(4)).toString() : '—');
  const mat = (m, kind) => `[${fmt(c[`${m.key}_${kind}11`][i])}, ${fmt(c[`${m.key}_${kind}12`][i])}; ${fmt(c[`${m.key}_${kind}21`][i])}, ${fmt(c[`${m.key}_${kind}22`][i])}]`;
  $('matrix-now').innerHTML = `<caption>At t = ${c.t[i].toFixed(2)} s (rows; 11, 12; 21, 22)</caption>
    <thead><tr><th scope="col">model</th><th scope="col">K_θ</th><th scope="col">D_θ</th><th scope="col">M_θ</th><th scope="col">|sin θ2|</th></tr></thead>
    <tbody>${MODELS.map((m) => `<tr><th scope="row"><span class="swatch s-${m.key}"></span>${m.label}</th><td>${mat(m, 'K')}</td><td>${mat(m, 'D')}</td><td>${mat(m, 'M')}</td><td>${fmt(c[`${m.key}_sing`][i])}</td></tr>`).join('')}</tbody>`;
}

function renderFigures() {
  if (!page.run) return;
  drawWorkspace(new CanvasBackend($('workspace')));
  drawTimePlots(new CanvasBackend($('timeplots')));
  drawMatrices(new CanvasBackend($('matrices')));
  renderMatrixNow();
  $('time-value').textContent = `${page.run.columns.t[page.index].toFixed(2)} s`;
}

function renderAll() {
  renderSummary();
  renderFigures();
}

// ---------------------------------------------------------------------------------------------
// Interaction

/// The drawing's coordinates of a pointer event: relative to the canvas's content box.
function canvasPoint(ev) {
  const cv = $('workspace');
  const r = cv.getBoundingClientRect();
  return page.toWorld(ev.clientX - r.left - cv.clientLeft, ev.clientY - r.top - cv.clientTop);
}

/// Client (window) coordinates of the world point (x, y) [m] on the workspace.
page.toClient = (x, y) => {
  const cv = $('workspace');
  const r = cv.getBoundingClientRect();
  const [sx, sy] = page.toScreen(x, y);
  return [r.left + cv.clientLeft + sx, r.top + cv.clientTop + sy];
};

function setupWorkspaceDrag() {
  const cv = $('workspace');
  cv.addEventListener('pointerdown', (ev) => {
    if (!page.run || !page.toScreen) return;
    const p = canvasPoint(ev);
    const tip = (page.dragArm ?? page.run.reply.arm0)[2];
    const [sx, sy] = page.toScreen(tip[0], tip[1]);
    const r = cv.getBoundingClientRect();
    const near = Math.hypot(ev.clientX - r.left - cv.clientLeft - sx, ev.clientY - r.top - cv.clientTop - sy) < 24;
    if ($('push').checked) {
      page.drag = { kind: 'push', from: [page.run.reply.x0[0], page.run.reply.x0[1]], to: p };
    } else if (near) {
      page.drag = { kind: 'pose' };
    } else {
      return;
    }
    cv.setPointerCapture(ev.pointerId);
    ev.preventDefault();
  });
  cv.addEventListener('pointermove', (ev) => {
    if (!page.drag) return;
    const p = canvasPoint(ev);
    if (page.drag.kind === 'pose') {
      const reply = JSON.parse(core.equilibrium_for_tip(JSON.stringify(page.state), p[0], p[1]));
      if (!reply.ok) return;
      const q = reply.joints_deg.map((v) => round(v, 2));
      const pts = JSON.parse(core.arm_points(JSON.stringify(page.state), q[0], q[1]));
      if (pts.ok) page.dragArm = pts.points;
      $('q1').value = q[0];
      $('q2').value = q[1];
      $('q1-range').value = q[0];
      $('q2-range').value = q[1];
      onControlChange();
    } else {
      page.drag.to = p;
      applyPush(false);
    }
    renderFigures();
  });
  const end = () => {
    if (!page.drag) return;
    if (page.drag.kind === 'push') applyPush(true);
    page.drag = null;
    page.dragArm = null;
    page.view = null;
    renderFigures();
  };
  cv.addEventListener('pointerup', end);
  cv.addEventListener('pointercancel', end);
}

/// "Push with the mouse": pulse 1 points along the drag and its amplitude is proportional to
/// the drag's length.
function applyPush(final) {
  const { from, to } = page.drag;
  const dx = to[0] - from[0];
  const dy = to[1] - from[1];
  const len = Math.hypot(dx, dy);
  if (len < 1e-6) return;
  const s = structuredClone(page.state);
  if (s.force.length === 0) s.force.push({ shape: 'sin2', start: 0, duration: 5, amplitude: 20, direction: [0, -1], rise: null });
  s.force[0].direction = [dx / len, dy / len];
  s.force[0].amplitude = round(len * PUSH_N_PER_M, 2);
  if ($('pulse-0-amplitude')) setPulseControls(0, s.force[0]);
  else toControls(s);
  page.changedAt = performance.now();
  request(s);
  if (final) $('status').textContent += ' Pushed.';
}

function download(name, type, text) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

function figureSvg() {
  const b = new SvgBackend(900, 700);
  // The SVG gets its own view; the canvas's mapping (for the pointer) is kept.
  const saved = { view: page.view, toWorld: page.toWorld, toScreen: page.toScreen };
  page.view = null;
  drawWorkspace(b);
  Object.assign(page, saved);
  // Legend.
  const items = [[CIC.label, CIC.color, []], ...MODELS.map((m) => [m.label, m.color, m.dash])];
  items.forEach(([label, color, dash], k) => {
    const y = 40 + 18 * k;
    b.polyline([[b.w - 120, y], [b.w - 90, y]], { color, width: label === 'CIC' ? 3 : 2, dash });
    b.text(b.w - 84, y, label, { size: 12, baseline: 'middle' });
  });
  return b.toString();
}

function setupControls() {
  const form = $('controls');
  form.addEventListener('submit', (e) => e.preventDefault());
  // Sliders and their number boxes mirror each other.
  form.addEventListener('input', (ev) => {
    const el = ev.target;
    if (el.id.endsWith('-range')) $(el.id.slice(0, -6)).value = el.value;
    else if ($(`${el.id}-range`)) $(`${el.id}-range`).value = el.value;
    if (el.id === 'robot-kind' || el.id === 'use-zeta' || el.id === 'push') return;
    onControlChange();
  });
  form.addEventListener('change', (ev) => {
    const el = ev.target;
    if (el.id === 'robot-kind') {
      const fum = el.value === 'fum-scara';
      $('l1').disabled = fum;
      $('l2').disabled = fum;
      onControlChange();
    } else if (el.id === 'use-zeta') {
      $('zeta').disabled = !el.checked;
      for (const k of ['xx', 'xy', 'yy']) $(`damping-${k}`).disabled = el.checked;
      onControlChange();
    }
  });
  form.addEventListener('click', (ev) => {
    const i = ev.target.dataset?.remove;
    if (i === undefined) return;
    const s = structuredClone(page.state);
    s.force.splice(Number(i), 1);
    toControls(s);
    page.changedAt = performance.now();
    request(s);
  });
  $('add-pulse').addEventListener('click', () => {
    const s = structuredClone(page.state);
    const last = s.force[s.force.length - 1];
    const start = last ? Math.min(last.start + last.duration + 1, Math.max(0, s.end_time - 1)) : 0;
    s.force.push({ shape: 'sin2', start, duration: Math.min(5, Math.max(0.1, s.end_time - start)), amplitude: 20, direction: [1, 0], rise: null });
    toControls(s);
    page.changedAt = performance.now();
    request(s);
  });
  $('canonical').addEventListener('click', () => {
    const s = JSON.parse(core.canonical_state());
    toControls(s);
    page.changedAt = performance.now();
    request(s);
  });
  $('copy-link').addEventListener('click', async () => {
    try {
      await navigator.clipboard.writeText(location.href);
      $('status').textContent = 'Link copied: it opens this view.';
    } catch {
      $('status').textContent = 'The address bar holds the link to this view.';
    }
  });
  $('download-toml').addEventListener('click', () => {
    const r = JSON.parse(core.scenario_toml(JSON.stringify(page.state)));
    if (!r.ok) {
      showMessage(`No scenario to download — \`${r.field}\`: ${r.message}.`, controlsOf(r.field));
      return;
    }
    download('explorer.toml', 'application/toml', r.toml);
  });
  $('download-svg').addEventListener('click', () => page.run && download('explorer-paths.svg', 'image/svg+xml', figureSvg()));
  $('download-png').addEventListener('click', () => {
    if (!page.run) return;
    const a = document.createElement('a');
    a.href = $('workspace').toDataURL('image/png');
    a.download = 'explorer-paths.png';
    document.body.append(a);
    a.click();
    a.remove();
  });
  // Animation.
  $('time').addEventListener('input', () => {
    page.index = Number($('time').value);
    renderFigures();
  });
  let last = null;
  const tick = (now) => {
    if (!page.playing || !page.run) return;
    const c = page.run.columns;
    const dt = c.t[1] - c.t[0] || 0.01;
    const adv = last === null ? 0 : ((now - last) / 1000) * 2 / dt; // twice real time
    last = now;
    page.index = Math.min(c.t.length - 1, page.index + Math.max(1, Math.round(adv)));
    $('time').value = String(page.index);
    renderFigures();
    if (page.index >= c.t.length - 1) {
      page.playing = false;
      $('play').textContent = 'Play';
      $('play').setAttribute('aria-pressed', 'false');
      return;
    }
    requestAnimationFrame(tick);
  };
  $('play').addEventListener('click', () => {
    if (!page.run) return;
    page.playing = !page.playing;
    $('play').textContent = page.playing ? 'Pause' : 'Play';
    $('play').setAttribute('aria-pressed', String(page.playing));
    if (page.playing) {
      if (page.index >= page.run.columns.t.length - 1) page.index = 0;
      last = null;
      requestAnimationFrame(tick);
    }
  });
  window.addEventListener('resize', () => { page.view = null; renderFigures(); });
}

function addViewToggle() {
  const sel = document.createElement('select');
  sel.id = 'zoom';
  sel.innerHTML = '<option value="paths">paths (zoomed)</option><option value="arm">whole workspace</option>';
  const label = document.createElement('label');
  label.htmlFor = 'zoom';
  label.textContent = 'View';
  const box = document.querySelector('.animation');
  box.append(label, sel);
  sel.addEventListener('change', () => { page.zoom = sel.value; page.view = null; renderFigures(); });
}

// ---------------------------------------------------------------------------------------------
// The closed loop (crates/impmap-wasm/src/closed_loop.rs): built from the page's state and
// stepped a chunk of control cycles per animation frame on this thread.

const LOOP_SECONDS = 5; // through the hand's reach (from 1 s to 4 s) and into its hold
const LOOP_CHUNK = 250; // control cycles per frame

/// Runs the closed loop of the current state for each method in turn, filling the table and
/// the plot as it goes; the results stay in `page.loop`.
async function runClosedLoop() {
  const button = $('loop-run');
  const status = $('loop-status');
  const state = JSON.stringify(page.state);
  const results = [];
  page.loop = { running: true, results };
  button.disabled = true;
  document.body.dataset.loop = 'running';
  try {
    for (const m of MODELS) {
      const engine = new core.LoopEngine();
      const reply = JSON.parse(engine.start(state, JSON.stringify({ method: m.key })));
      if (!reply.ok) {
        engine.free();
        showMessage(`The closed loop cannot be built — ${reply.field}: ${reply.message}`);
        status.textContent = '';
        return;
      }
      const width = reply.columns.length;
      const col = Object.fromEntries(reply.columns.map((c, i) => [c, i]));
      const r = { model: m, cycles: 0, maxError: 0, t: [0], cmdY: [reply.initial[col.cmd_y]], twinY: [reply.initial[col.twin_y]], last: reply.initial, failure: '' };
      results.push(r);
      const cycles = Math.round(LOOP_SECONDS / 1e-3);
      while (r.cycles < cycles) {
        const rows = engine.step(Math.min(LOOP_CHUNK, cycles - r.cycles));
        const n = rows.length / width;
        for (let k = 0; k < n; k += 1) {
          const o = k * width;
          const e = Math.hypot(rows[o + col.cmd_x] - rows[o + col.twin_x], rows[o + col.cmd_y] - rows[o + col.twin_y]);
          if (!(e <= r.maxError)) r.maxError = e;
          r.t.push(rows[o + col.t]);
          r.cmdY.push(rows[o + col.cmd_y]);
          r.twinY.push(rows[o + col.twin_y]);
        }
        if (n > 0) r.last = rows.slice((n - 1) * width, n * width);
        r.cycles = engine.cycles();
        r.failure = engine.failure();
        status.textContent = `${m.label}: ${(r.cycles * 1e-3).toFixed(2)} s`;
        renderLoop(results, col);
        if (r.failure || n === 0) break;
        await new Promise((resolve) => requestAnimationFrame(resolve));
      }
      engine.free();
    }
    status.textContent = `done: ${LOOP_SECONDS} s of each method`;
  } finally {
    page.loop.running = false;
    button.disabled = false;
    document.body.dataset.loop = 'done';
  }
}

function renderLoop(results, col) {
  const body = document.querySelector('#loop-table tbody');
  body.replaceChildren(...results.map((r) => {
    const tr = document.createElement('tr');
    tr.dataset.model = r.model.key;
    const tip = (x, y) => `(${fixed4(x)}, ${fixed4(y)})`;
    const cells = [r.model.label, String(r.cycles), sci(r.maxError),
      tip(r.last[col.cmd_x], r.last[col.cmd_y]), tip(r.last[col.twin_x], r.last[col.twin_y]), r.failure || '—'];
    cells.forEach((text, i) => {
      const td = document.createElement(i === 0 ? 'th' : 'td');
      if (i === 0) { td.scope = 'row'; td.className = `m-${r.model.key}`; }
      if (i === 2) td.className = 'loop-error';
      td.textContent = text;
      tr.append(td);
    });
    return tr;
  }));
  drawLoop(results);
}

/// y(t) of the commanded tip (each method's colour) and of its CIC twin (black, thin).
function drawLoop(results) {
  const canvas = $('loop-plot');
  const ctx = canvas.getContext('2d');
  const w = canvas.width;
  const h = canvas.height;
  ctx.clearRect(0, 0, w, h);
  const pad = { l: 60, r: 10, t: 10, b: 26 };
  let lo = Infinity;
  let hi = -Infinity;
  for (const r of results) for (const v of [...r.cmdY, ...r.twinY]) { if (v < lo) lo = v; if (v > hi) hi = v; }
  if (!(hi > lo)) { hi = lo + 1e-3; lo -= 1e-3; }
  const X = (t) => pad.l + (t / LOOP_SECONDS) * (w - pad.l - pad.r);
  const Y = (v) => pad.t + (1 - (v - lo) / (hi - lo)) * (h - pad.t - pad.b);
  ctx.strokeStyle = '#888';
  ctx.lineWidth = 1;
  ctx.strokeRect(pad.l, pad.t, w - pad.l - pad.r, h - pad.t - pad.b);
  ctx.fillStyle = '#555';
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillText(`${hi.toFixed(4)} m`, 2, pad.t + 10);
  ctx.fillText(`${lo.toFixed(4)} m`, 2, h - pad.b);
  ctx.fillText('y(t): command (colour) and CIC twin (black)', pad.l + 6, h - 8);
  const line = (t, ys, style, width, dash) => {
    ctx.beginPath();
    ctx.strokeStyle = style;
    ctx.lineWidth = width;
    ctx.setLineDash(dash);
    ys.forEach((v, i) => (i === 0 ? ctx.moveTo(X(t[i]), Y(v)) : ctx.lineTo(X(t[i]), Y(v))));
    ctx.stroke();
    ctx.setLineDash([]);
  };
  for (const r of results) {
    line(r.t, r.twinY, CIC.color, 1, []);
    line(r.t, r.cmdY, r.model.color, 2, r.model.dash);
  }
}

async function main() {
  try {
    await init();
  } catch (e) {
    $('status').textContent = '';
    showMessage(`The WebAssembly core could not be loaded (${e}). Serve this folder over HTTP, e.g. with \`impmap explore\`.`);
    return;
  }
  setupControls();
  setupWorkspaceDrag();
  $('loop-run').addEventListener('click', () => { if (!page.loop?.running) runClosedLoop(); });
  addViewToggle();
  const fromUrl = stateFromUrl();
  let s = fromUrl.state;
  if (fromUrl.error) {
    s = null;
    showMessage(`This link's state cannot be used — ${fromUrl.error}. Showing the canonical scenario instead.`);
    document.body.dataset.urlError = 'true';
  }
  if (!s) s = JSON.parse(core.canonical_state());
  toControls(s);
  const keepMessage = fromUrl.error;
  if (keepMessage) {
    // The first full result clears messages; show the URL problem again after it (the
    // address keeps the link's text until a control changes).
    page.state = s;
    page.requested += 1;
    const id = page.requested;
    post(lanes.full, { id, state: s });
    page.inFlight = true;
    const l = lanes.full;
    const original = l.worker.onmessage;
    l.worker.onmessage = (ev) => {
      original(ev);
      l.worker.onmessage = original;
      showMessage(`This link's state cannot be used — ${fromUrl.error}. Showing the canonical scenario instead.`);
    };
  } else {
    request(s);
  }
}

main();
