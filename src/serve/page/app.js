// The design explorer: sliders over the problem, the server's answers drawn on the
// page's own canvas plotter (time response, gauge) and the server's own SVG figures
// (universal chart, safe region). Every request body is the problem as JSON, with the
// sections and keys of the problem file.
'use strict';

const $ = (id) => document.getElementById(id);

// The parameters on sliders: a path in the problem (its linear path: the page names it
// and writes it as the problem's units do), its label (and a rotary problem's, where it
// differs), its unit in linear units, a scale, and for the keys of a friction model alone
// a starting value (which models take which key is the schema's); the motor's are shown
// where the problem's drive is a motor, those with `only` in those units alone.
const PARAMS = [
  { path: 'system.mass', label: 'mass m', rotary: 'inertia J', unit: 'kg', scale: 'log' },
  { path: 'system.stiffness', label: 'stiffness k', rotary: 'torsional stiffness k', unit: 'N/m', scale: 'log' },
  { path: 'system.damping_ratio', label: 'damping ratio ζ', unit: '', scale: 'lin', min: 0, max: 1 },
  { path: 'system.drive_velocity', label: 'drive velocity u', rotary: 'drive speed Ω', unit: 'm/s', scale: 'log' },
  // A rotary load's friction is given as torques: no coefficient without a normal force and a radius.
  { path: 'friction.mu', label: 'friction coefficient μ', unit: '', scale: 'log', only: 'linear' },
  { path: 'friction.kinetic_force', label: 'kinetic friction force F_c', rotary: 'kinetic friction torque T_c', unit: 'N', scale: 'log', only: 'rotary' },
  { path: 'friction.static_ratio', label: 'F_s / F_c', rotary: 'T_s / T_c', unit: '', scale: 'lin', min: 1, max: 3 },
  { path: 'friction.stribeck_velocity', label: 'Stribeck velocity v_s', rotary: 'Stribeck speed ω_s', unit: 'm/s', scale: 'log', initial: 0.01 },
  { path: 'friction.stribeck_exponent', label: 'Stribeck exponent δ', unit: '', scale: 'lin', min: 0.5, max: 4, initial: 2 },
  { path: 'friction.viscous', label: 'viscous friction σ_v', unit: 'N·s/m', scale: 'lin', min: 0, max: 2, initial: 0 },
  { path: 'friction.sigma0', label: 'bristle stiffness σ0', unit: 'N/m', scale: 'log', initial: 1e5 },
  { path: 'friction.sigma1', label: 'bristle damping σ1', unit: 'N·s/m', scale: 'log', initial: 316.2 },
  { path: 'friction.sigma2', label: 'viscous friction σ2', unit: 'N·s/m', scale: 'lin', min: 0, max: 2, initial: 0.4 },
  { path: 'friction.stuck_velocity', label: 'stuck below |v|', rotary: 'stuck below |ω|', unit: 'm/s', scale: 'log', initial: 1e-4 },
  { path: 'drive.inertia', label: 'motor inertia J', rotary: 'motor inertia J_m', unit: 'kg', scale: 'log', motor: true },
  { path: 'drive.kp', label: 'speed-loop gain k_p', unit: 'N·s/m', scale: 'log', motor: true },
  { path: 'drive.ki', label: 'integral gain k_i', unit: 'N/m', scale: 'log', motor: true },
];

// The words of the page's own text that name a block or a rotating load.
const WORDS = {
  linear: {
    position: 'position x', spring: 'spring force', velocity: 'velocity', load: 'load v', friction: 'friction force',
    velocityOf: 'velocity v', margin: 'v_min/u', u: 'u', moved: 'moved', drop: 'F_s while stuck, F_c while sliding',
  },
  rotary: {
    position: 'angle θ', spring: 'spring torque', velocity: 'speed', load: 'load ω', friction: 'friction torque',
    velocityOf: 'speed ω', margin: 'ω_min/Ω', u: 'Ω', moved: 'turned', drop: 'T_s while stuck, T_c while sliding',
  },
};

// The required margin offered when the problem sets no design.margin: a little clear of
// the stick-slip boundary, where margin 0 would leave the least damping on the edge.
const OFFERED_MARGIN = 0.05;

// What the page reads from the server at load: the friction models and the keys of each
// (GET /api/schema), the parameters a map or a design may vary, and the metrics with their
// units in the order the CLI prints them (GET /api/metrics).
const server = {
  models: [], // [{ name, description, exact }]
  modelKeys: {}, // model → the [friction] keys of that model alone
  mapAxes: [],
  varyParams: [],
  metrics: [], // [{ name, unit }]
  names: { paths: {}, units: {} }, // the problem's units: linear path → its path, linear unit → its unit (GET /api/units)
};

const state = {
  problem: null, // the problem as JSON in its own units' keys, either-or pairs written as ζ, μ (or T_c) and F_s/F_c
  units: 'linear', // the problem's system.units
  sliders: {},
  series: null,
  metrics: null,
  least: null,
  risk: null, // the last answer of /api/risk (a problem with [uncertainty] alone)
  start: null, // the starting problem as normalised: the values of the drawn parameters sent to /api/risk
  inputAt: null, // performance.now() of the latest slider input not yet drawn
};
// What the browser test reads: input → redraw times (ms), and the time response's panels as
// last drawn (each one's label, line names and colours, and its rows of the canvas in CSS px).
window.stickslip = { redraws: [], state, panels: [] };

// The path in the problem's units of the quantity at the linear path `path`, and back.
function named(path) {
  return server.names.paths[path] || path;
}

function linearPath(path) {
  const found = Object.keys(server.names.paths).find((linear) => server.names.paths[linear] === path);
  return found || path;
}

// A linear unit in the problem's units.
function unitOf(unit) {
  return server.names.units[unit] || unit;
}

function words() {
  return WORDS[state.units];
}

function label(p) {
  return (state.units === 'rotary' && p.rotary) || p.label;
}

// The value of the quantity at the linear path `path`, written under its name in the problem's units.
function get(path) {
  const [section, key] = named(path).split('.');
  return state.problem[section] ? state.problem[section][key] : undefined;
}

function set(path, value) {
  const [section, key] = named(path).split('.');
  state.problem[section] = state.problem[section] || {};
  state.problem[section][key] = value;
}

function drop(path) {
  const [section, key] = named(path).split('.');
  if (state.problem[section]) delete state.problem[section][key];
}

// From the problem file's schema: the friction models, each with the keys it alone takes (a
// key some model refuses, by the rule "the keys that model = m requires, and those of other
// models it refuses", belongs to the models that do not refuse it), and the parameters that
// a map and a design may vary.
function readSchema(schema) {
  const at = (value, ...keys) => keys.reduce((v, key) => (v === undefined || v === null ? undefined : v[key]), value);
  const refused = {};
  for (const rule of schema.$defs.FrictionSpec.allOf) {
    const m = at(rule, 'if', 'properties', 'model', 'const');
    const then = at(rule, 'then', 'properties');
    if (m === undefined || !then) continue;
    refused[m] = Object.keys(then).filter((key) => then[key] === false);
  }
  const own = [...new Set(Object.values(refused).flat())];
  // The models that the exact engine solves, from the schema's rule on simulation.engine.
  const exact = (schema.allOf || [])
    .filter((rule) => at(rule, 'if', 'properties', 'simulation', 'properties', 'engine', 'const') === 'exact')
    .map((rule) => at(rule, 'then', 'properties', 'friction', 'properties', 'model', 'const'));
  server.models = schema.$defs.FrictionModel.oneOf.map((m) => ({ name: m.const, description: m.description, exact: exact.includes(m.const) }));
  for (const { name } of server.models) server.modelKeys[name] = own.filter((key) => !(refused[name] || []).includes(key));
  // The page writes each either-or pair as its slider's key (ζ, μ, F_s/F_c).
  const onSliders = (paths) => paths.filter((path) => PARAMS.some((p) => p.path === path));
  server.mapAxes = onSliders(schema.$defs.SafeRegionSpec.properties.x.enum);
  server.varyParams = onSliders(schema.$defs.VarySpec.properties.param.enum);
}

// Whether a slider's parameter is one the current model (and drive) takes.
function used(p) {
  if (p.only && p.only !== state.units) return false;
  if (p.motor) return hasMotor();
  const [section, key] = p.path.split('.');
  const own = Object.values(server.modelKeys).flat();
  return section !== 'friction' || !own.includes(key) || server.modelKeys[model()].includes(key);
}

// Whether a map or a design may offer the parameter at `path`: one on a slider now shown.
function offered(path) {
  return used(PARAMS.find((p) => p.path === path));
}

function model() {
  return (state.problem.friction && state.problem.friction.model) || 'stiction';
}

// Whether the problem's drive is a motor under speed control (else the ideal drive).
function hasMotor() {
  return Boolean(state.problem.drive && state.problem.drive.model === 'motor');
}

function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
}

function fmt(v, digits = 4) {
  if (v === null || v === undefined) return '—';
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  if (typeof v !== 'number') return String(v);
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(digits - 1).replace('e+', 'e');
  return String(Number(v.toPrecision(digits)));
}

// The starting problem with its either-or pairs as the sliders' keys (ζ, μ, F_s/F_c; a
// rotary problem's friction as its kinetic torque T_c, which has no coefficient).
function normalise() {
  const problem = state.problem;
  const s = (problem.system = problem.system || {});
  const f = (problem.friction = problem.friction || {});
  const g = s.gravity || 9.81;
  if (get('system.damping') !== undefined && get('system.damping_ratio') === undefined) {
    set('system.damping_ratio', get('system.damping') / (2 * Math.sqrt(get('system.stiffness') * get('system.mass'))));
  }
  drop('system.damping');
  const kinetic = state.units === 'rotary' || get('friction.kinetic_force') !== undefined
    ? get('friction.kinetic_force')
    : f.mu * get('system.mass') * g;
  if (state.units !== 'rotary') {
    if (f.mu === undefined) f.mu = kinetic / (get('system.mass') * g);
    drop('friction.kinetic_force');
  }
  if (get('friction.static_ratio') === undefined && get('friction.static_force') !== undefined) {
    set('friction.static_ratio', get('friction.static_force') / kinetic);
  }
  drop('friction.static_force');
  s.damper = s.damper || 'drive';
  f.model = f.model || 'stiction';
}

// ---------------------------------------------------------------------------------------------
// Requests.

async function api(path, body, as = 'json') {
  const response = await fetch(path, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  if (!response.ok) {
    let message = `HTTP ${response.status}`;
    try { message = (await response.json()).error; } catch (_) { /* not JSON */ }
    throw new Error(message);
  }
  return as === 'json' ? response.json() : response.text();
}

function body(extra) {
  return Object.assign(JSON.parse(JSON.stringify(state.problem)), extra || {});
}

function showError(message) {
  $('error').textContent = message || '';
}

// One request in flight per kind; a change while it runs sends one more when it ends.
function coalesced(run) {
  let busy = false;
  let again = false;
  const go = async () => {
    if (busy) { again = true; return; }
    busy = true;
    try { await run(); } finally {
      busy = false;
      if (again) { again = false; go(); }
    }
  };
  return go;
}

const refreshResponse = coalesced(async () => {
  const sentAfter = state.inputAt;
  const sent = performance.now();
  let answered = sent;
  try {
    const answer = await api('/api/simulate', body({ series: true }));
    answered = performance.now();
    state.series = answer.series;
    state.metrics = answer.metrics;
    showError('');
    drawResponse();
    showMetrics();
    for (const tr of $('vary').querySelectorAll('tbody tr')) tr.querySelector('.now').textContent = fmt(get(tr.dataset.path));
  } catch (e) {
    showError(e.message);
  }
  if (sentAfter !== null) {
    const now = performance.now();
    const ms = now - sentAfter;
    window.stickslip.redraws.push({ total: ms, request: answered - sent, draw: now - answered });
    if (state.inputAt === sentAfter) state.inputAt = null;
    window.dispatchEvent(new CustomEvent('stickslip:redrawn', { detail: ms }));
  }
  // The least damping and the chart follow once the slider rests, so that while it moves
  // the time response has the server and the page to itself.
  clearTimeout(slowTimer);
  slowTimer = setTimeout(() => { refreshLeast(); refreshRisk(); refreshChart(); }, state.inputAt === null ? 120 : 250);
});
let slowTimer = null;

const refreshLeast = coalesced(async () => {
  const margin = Number($('margin').value);
  const problem = body();
  problem.design = Object.assign({}, problem.design || {}, { margin });
  delete problem.design.vary;
  try {
    const answer = await api('/api/min-damping', problem);
    state.least = answer;
    const free = answer.status === 'optimal';
    // Under design.max_sticking_time the requirement is the stick, and the margin informative.
    const limit = answer.sticking && answer.sticking.max_sticking_time;
    const meets = limit === null || limit === undefined
      ? `margin ${fmt(answer.margin)} (required ≥ ${fmt(margin)})`
      : `every steady stick at most ${fmt(answer.sticking.sticking_time)} s (limit ${fmt(limit)} s; margin ${fmt(answer.margin)}, informative)`;
    $('least').innerHTML = free
      ? `ζ* = <b id="least-value">${fmt(answer.damping_ratio)}</b> (c = ${fmt(answer.damping)} ${unitOf('N·s/m')}) gives ${meets}` +
        ` over ${answer.checked.points} checked point(s); now ζ = ${fmt(get('system.damping_ratio'))}.`
      : `no damping up to ζ = ${fmt(answer.max_damping_ratio)} reaches the margin (${answer.status}).`;
    $('apply-least').disabled = !free;
  } catch (e) {
    state.least = null;
    $('least').textContent = e.message;
    $('apply-least').disabled = true;
  }
});

// The either-or partner of a key (as the problem reader pairs them): a draw of one sets the quantity of both.
const PARTNERS = {
  'system.damping': 'system.damping_ratio', 'system.damping_ratio': 'system.damping',
  'friction.mu': 'friction.kinetic_force', 'friction.kinetic_force': 'friction.mu',
  'friction.static_ratio': 'friction.static_force', 'friction.static_force': 'friction.static_ratio',
};

// The linear paths of the parameters that the problem's [uncertainty] draws (`friction.mu`, …).
function drawn() {
  const table = state.problem.uncertainty || {};
  const paths = [];
  for (const [key, value] of Object.entries(table)) {
    if (value === null || typeof value !== 'object') continue; // samples, seed
    if (key.includes('.')) { paths.push(linearPath(key)); continue; }
    for (const [inner, law] of Object.entries(value)) {
      if (law !== null && typeof law === 'object') paths.push(linearPath(`${key}.${inner}`));
    }
  }
  return paths;
}

// Why an estimate stopped (the answer's `stopped`), in the readout's words.
const STOPPED = {
  tolerance: 'within risk.tolerance', max_samples: 'at risk.max_samples',
  exact: 'exact (one uncertain parameter)', bound: 'a bound (every parameter monotone)',
};

function hasUncertainty() {
  return Boolean(state.problem.uncertainty);
}

// The probability of failing the requirement under [uncertainty], for the design on the
// sliders but for the drawn parameters: their sliders are not sent (the draws would ignore
// them, as `stickslip risk` refuses a --set of one), the starting problem's values are.
const refreshRisk = coalesced(async () => {
  if (!hasUncertainty()) return;
  const margin = Number($('margin').value);
  const problem = body();
  problem.design = Object.assign({}, problem.design || {}, { margin });
  const quantities = drawn();
  for (const path of quantities.flatMap((p) => [p, PARTNERS[p]]).filter(Boolean)) {
    const [section, key] = named(path).split('.');
    const start = (state.start[section] || {})[key];
    if (start === undefined) {
      if (problem[section]) delete problem[section][key];
    } else {
      problem[section] = problem[section] || {};
      problem[section][key] = start;
    }
  }
  const labels = quantities.map((path) => {
    const p = PARAMS.find((q) => q.path === path || q.path === PARTNERS[path]);
    return p ? label(p) : named(path);
  });
  $('risk-note').textContent = `Drawn from [uncertainty]: ${labels.join(', ')}. Their sliders do not move this` +
    " probability: the file's values are sent for them (the draws replace them; stickslip risk refuses a --set of" +
    ' one), so change their distributions in the problem file. The required margin is the one above.';
  $('risk-readout').classList.add('busy');
  try {
    const a = await api('/api/risk', problem);
    state.risk = a;
    const what = a.method === 'boundary' ? 'lines' : 'draws';
    const check = a.agrees === false ? '; its check by direct draws disagrees' : '';
    $('risk').innerHTML = `probability of ${escapeHtml(a.criterion)}: <b id="risk-value">${fmt(a.probability)}</b>` +
      ` (95 % ${fmt(a.interval[0])} … ${fmt(a.interval[1])}), ${a.samples} ${what}, ${a.method} method` +
      `, ${STOPPED[a.stopped] || a.stopped}${check}.`;
  } catch (e) {
    state.risk = null;
    $('risk').textContent = e.message;
  }
  $('risk-readout').classList.remove('busy');
});

const refreshChart = coalesced(async () => {
  const m = model();
  if (hasMotor()) {
    // The chart's ζ*(β) is that of a block driven at exactly u; a motor under speed control
    // adds its own dynamics, which the chart's two numbers do not hold.
    $('chart').innerHTML = '<p class="note" id="chart-note">The universal chart ζ*(β) is that of the ideal drive' +
      ` (the spring's far end ${words().moved} at exactly ${words().u}): it does not describe a design driven by a motor under speed` +
      ' control, so none is marked on it. The least damping and the safe region on this page are those of the' +
      ' motor drive.</p>';
    return;
  }
  if (m !== 'stiction') {
    // The chart places a design by its friction drop F_s − F_c alone, which is the stiction
    // model's whole law: it has nothing to say of a friction curve that falls with velocity.
    $('chart').innerHTML = `<p class="note" id="chart-note">The universal chart ζ*(β) is the stiction model's` +
      ` (${words().drop}): it does not describe a ${m} design, so none is marked on it.` +
      ` The least damping and the safe region on this page are those of the ${m} model; choose the stiction` +
      ' model to see the chart.</p>';
    return;
  }
  const problem = body({ svg: true });
  delete problem.safe_region;
  try {
    $('chart').innerHTML = await api('/api/safe-region', problem, 'text');
  } catch (e) {
    $('chart').textContent = e.message;
  }
});

const refreshMap = coalesced(async () => {
  const x = named($('map-x').value);
  const y = named($('map-y').value);
  const problem = body({ svg: true });
  problem.safe_region = Object.assign({}, problem.safe_region || {}, { x, y });
  problem.design = Object.assign({}, problem.design || {}, { margin: Number($('margin').value) });
  $('map').classList.add('busy');
  try {
    $('map').innerHTML = await api('/api/safe-region', problem, 'text');
  } catch (e) {
    $('map').textContent = e.message;
  }
  $('map').classList.remove('busy');
});

let mapTimer = null;
function changed() {
  state.inputAt = state.inputAt === null ? performance.now() : state.inputAt;
  // A design answer is for the design it was asked for: once that changes it is withdrawn.
  const answer = $('design-answer');
  if (answer.dataset.shown) {
    delete answer.dataset.shown;
    answer.innerHTML = '<p class="note">the design changed since the last query: run design again</p>';
  }
  refreshResponse();
  clearTimeout(mapTimer);
  mapTimer = setTimeout(refreshMap, 400);
}

// ---------------------------------------------------------------------------------------------
// Sliders with number boxes.

function sliderRange(p, value) {
  if (p.scale === 'lin') return [Math.min(p.min, value), Math.max(p.max, value)];
  const v = value > 0 ? value : 1;
  return [v / 100, v * 100];
}

function toSlider(p, value) {
  const [lo, hi] = state.sliders[p.path].range;
  const s = p.scale === 'log' ? Math.log(value / lo) / Math.log(hi / lo) : (value - lo) / (hi - lo);
  return Math.round(1000 * Math.min(1, Math.max(0, s)));
}

function fromSlider(p, position) {
  const [lo, hi] = state.sliders[p.path].range;
  const s = position / 1000;
  const v = p.scale === 'log' ? lo * Math.pow(hi / lo, s) : lo + s * (hi - lo);
  return Number(v.toPrecision(4));
}

function buildSliders() {
  const box = $('sliders');
  box.innerHTML = '';
  for (const p of PARAMS) {
    const id = p.path.replace('.', '-');
    const row = document.createElement('div');
    row.className = 'row slider-row';
    row.dataset.path = p.path;
    row.innerHTML =
      `<label for="slider-${id}">${label(p)}${p.unit ? ` <span class="unit">(${unitOf(p.unit)})</span>` : ''}</label>` +
      `<input type="range" id="slider-${id}" min="0" max="1000" step="1">` +
      `<input type="number" id="number-${id}" step="any" aria-label="${label(p)}">`;
    box.appendChild(row);
    const slider = row.querySelector('input[type=range]');
    const number = row.querySelector('input[type=number]');
    state.sliders[p.path] = { row, slider, number, range: [0, 1] };
    slider.addEventListener('input', () => {
      const v = fromSlider(p, Number(slider.value));
      set(p.path, v);
      number.value = v;
      changed();
    });
    number.addEventListener('change', () => {
      const v = Number(number.value);
      if (!Number.isFinite(v)) return;
      set(p.path, v);
      placeSlider(p);
      changed();
    });
  }
  showSliders();
}

function placeSlider(p) {
  const s = state.sliders[p.path];
  const value = get(p.path);
  const [lo, hi] = s.range;
  if (!(value >= lo && value <= hi) || (p.scale === 'log' && value > 0 && lo <= 0)) s.range = sliderRange(p, value);
  s.slider.value = toSlider(p, value);
  s.number.value = value;
}

function showSliders() {
  for (const p of PARAMS) {
    const s = state.sliders[p.path];
    s.row.hidden = !used(p);
    if (s.row.hidden) continue;
    if (get(p.path) === undefined) set(p.path, p.initial);
    s.range = sliderRange(p, get(p.path));
    placeSlider(p);
  }
}

function setModel(m) {
  const f = state.problem.friction;
  for (const key of Object.values(server.modelKeys).flat()) {
    if (!server.modelKeys[m].includes(key)) delete f[key];
  }
  f.model = m;
  if (m === 'lugre' && f.sigma1 === undefined && f.sigma0 === undefined) {
    f.sigma0 = 1e5;
    f.sigma1 = Number(Math.sqrt(1e5 * get('system.mass')).toPrecision(4));
  }
  showSliders();
  changed();
}

// ---------------------------------------------------------------------------------------------
// The canvas plotter: three panels over one time axis, stick phases shaded.

function niceTicks(lo, hi, count) {
  const span = hi - lo || Math.abs(hi) || 1;
  const raw = span / count;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw);
  const ticks = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) ticks.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  return ticks;
}

function drawResponse() {
  const canvas = $('response');
  const dpr = window.devicePixelRatio || 1;
  const width = canvas.clientWidth || 900;
  const height = canvas.clientHeight || 420;
  if (canvas.width !== Math.round(width * dpr)) canvas.width = Math.round(width * dpr);
  if (canvas.height !== Math.round(height * dpr)) canvas.height = Math.round(height * dpr);
  const ctx = canvas.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, width, height);
  const s = state.series;
  if (!s || s.t.length < 2) return;
  const k = get('system.stiffness');
  const u = get('system.drive_velocity');
  const colours = ['#1f5fa8', '#2a8a4a', '#b3541e', '#7a3fb0'];
  const w = words();
  const friction = `${w.friction} (${unitOf('N')})`;
  const first = $('view').value === 'spring'
    ? { label: `${w.spring} (${unitOf('N')})`, lines: [s.t.map((t, i) => k * (u * t - s.x[i]))] }
    : { label: `${w.position} (${unitOf('m')})`, lines: [s.x] };
  const panels = s.motor_speed
    ? [first,
      { label: `${w.velocity} (${unitOf('m/s')}):`, lines: [s.v, s.motor_speed], colours: [colours[1], colours[3]], names: [w.load, 'motor ω_m'] },
      { label: friction, lines: [s.friction] },
      { label: `motor torque τ (${unitOf('N')})`, lines: [s.motor_torque] }]
    : [first, { label: `${w.velocityOf} (${unitOf('m/s')})`, lines: [s.v] }, { label: friction, lines: [s.friction] }];
  const left = 70, right = 12, top = 8, bottom = 28, gap = 14;
  const plotW = width - left - right;
  const plotH = (height - top - bottom - gap * (panels.length - 1)) / panels.length;
  const t0 = s.t[0], t1 = s.t[s.t.length - 1];
  const X = (t) => left + ((t - t0) / (t1 - t0)) * plotW;
  ctx.font = '11px system-ui, sans-serif';
  window.stickslip.panels = panels.map((panel, n) => ({
    label: panel.label, names: panel.names || [], colours: panel.colours || [colours[n]],
    top: top + n * (plotH + gap), height: plotH,
  }));
  panels.forEach((panel, n) => {
    const y0 = top + n * (plotH + gap);
    let lo = Infinity, hi = -Infinity;
    for (const data of panel.lines) for (const v of data) { if (v < lo) lo = v; if (v > hi) hi = v; }
    if (lo === hi) { lo -= 1e-9 + Math.abs(lo) * 0.1; hi += 1e-9 + Math.abs(hi) * 0.1; }
    const pad = (hi - lo) * 0.06;
    lo -= pad; hi += pad;
    const Y = (v) => y0 + plotH - ((v - lo) / (hi - lo)) * plotH;
    // Stick phases.
    ctx.fillStyle = 'rgba(214, 69, 65, 0.13)';
    let start = null;
    for (let i = 0; i < s.t.length; i++) {
      const stuck = s.mode[i] === 'stick';
      if (stuck && start === null) start = s.t[i];
      if ((!stuck || i === s.t.length - 1) && start !== null) {
        ctx.fillRect(X(start), y0, Math.max(1, X(s.t[i]) - X(start)), plotH);
        start = null;
      }
    }
    ctx.strokeStyle = '#bbb';
    ctx.lineWidth = 1;
    ctx.strokeRect(left, y0, plotW, plotH);
    ctx.fillStyle = '#444';
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (const tick of niceTicks(lo, hi, 3)) {
      ctx.fillText(fmt(tick, 3), left - 5, Y(tick));
      ctx.strokeStyle = '#eee';
      ctx.beginPath(); ctx.moveTo(left, Y(tick)); ctx.lineTo(left + plotW, Y(tick)); ctx.stroke();
    }
    ctx.textAlign = 'left';
    ctx.textBaseline = 'top';
    ctx.fillText(panel.label, left + 6, y0 + 4);
    // A panel of several lines names each in its colour after the label.
    let at = left + 6 + ctx.measureText(panel.label).width;
    for (const [line, name] of (panel.names || []).entries()) {
      ctx.fillStyle = panel.colours[line];
      ctx.fillText(` ${name}`, at, y0 + 4);
      at += ctx.measureText(` ${name}`).width;
    }
    ctx.fillStyle = '#444';
    panel.lines.forEach((data, line) => {
      ctx.strokeStyle = panel.colours ? panel.colours[line] : colours[n];
      ctx.lineWidth = 1.4;
      ctx.beginPath();
      // At most two points per pixel column: the extremes, so that no peak is lost.
      const step = Math.max(1, Math.floor(s.t.length / (plotW * 2)));
      for (let i = 0; i < s.t.length; i += step) {
        let a = data[i], b = a;
        for (let j = i + 1; j < Math.min(i + step, s.t.length); j++) { a = Math.min(a, data[j]); b = Math.max(b, data[j]); }
        const x = X(s.t[i]);
        if (i === 0) ctx.moveTo(x, Y(data[0]));
        ctx.lineTo(x, Y(a));
        if (b !== a) ctx.lineTo(x, Y(b));
      }
      ctx.stroke();
    });
  });
  ctx.fillStyle = '#444';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'top';
  for (const tick of niceTicks(t0, t1, 8)) ctx.fillText(fmt(tick, 3), X(tick), height - bottom + 6);
  ctx.fillText('time (s)', left + plotW / 2, height - 12);
}

// ---------------------------------------------------------------------------------------------
// Metrics, gauge, verdict.

function showMetrics() {
  const m = state.metrics;
  const verdict = $('verdict');
  verdict.textContent = m.stick_slip ? 'stick-slip' : 'free';
  verdict.className = 'verdict ' + (m.stick_slip ? 'bad' : 'good');
  // A motor drive's metrics are in the answers that have a motor alone.
  const rows = server.metrics.filter(({ name }) => name in m).map(({ name, unit }) =>
    `<tr id="metric-${name}"><th>${name.replace(/_/g, ' ')}</th><td>${fmt(resolved(unit, m[name]), 6)}</td><td class="unit">${unitOf(unit)}</td></tr>`);
  $('metrics').querySelector('tbody').innerHTML = rows.join('');
  drawGauge(m.velocity_margin, Number($('margin').value));
}

// A velocity closer to 0 than u·ε, the spacing of doubles near the drive velocity u in
// which the engines compute v, is not resolved: a velocity amplitude that small (an
// oscillation decayed for hundreds of cycles) is a round-off zero, and shown as 0
// (`unit` is the metric's linear unit).
function resolved(unit, value) {
  const u = get('system.drive_velocity');
  return unit === 'm/s' && typeof value === 'number' && Math.abs(value) < u * Number.EPSILON ? 0 : value;
}

// The velocity margin v_min/u on a bar from −1 to 1: below 0 the block stops (sticks).
function drawGauge(margin, target) {
  const w = 300, h = 54, x0 = 10, x1 = w - 10;
  const clamp = (v) => Math.max(-1, Math.min(1, v));
  const X = (v) => x0 + ((clamp(v) + 1) / 2) * (x1 - x0);
  const color = margin >= target ? '#2a8a4a' : '#d64541';
  const value = margin === null || margin === undefined ? '—' : fmt(margin, 3);
  $('gauge').innerHTML =
    `<svg viewBox="0 0 ${w} ${h}" width="${w}" height="${h}" role="img" aria-label="velocity margin ${value}">` +
    `<rect x="${x0}" y="14" width="${X(0) - x0}" height="14" fill="#f6d5d4"/>` +
    `<rect x="${X(0)}" y="14" width="${x1 - X(0)}" height="14" fill="#d7eedd"/>` +
    (margin === null || margin === undefined ? '' : `<rect x="${Math.min(X(0), X(margin))}" y="17" width="${Math.abs(X(margin) - X(0))}" height="8" fill="${color}"/>`) +
    `<line x1="${X(target)}" x2="${X(target)}" y1="10" y2="32" stroke="#333" stroke-dasharray="2,2"/>` +
    `<text x="${x0}" y="44" font-size="10">−1</text><text x="${X(0)}" y="44" font-size="10" text-anchor="middle">0</text>` +
    `<text x="${x1}" y="44" font-size="10" text-anchor="end">1</text>` +
    `<text x="${w / 2}" y="10" font-size="11" text-anchor="middle">velocity margin ${words().margin} = ${value}</text></svg>`;
}

// ---------------------------------------------------------------------------------------------
// The design query.

function buildVary() {
  const tbody = $('vary').querySelector('tbody');
  const given = ((state.problem.design || {}).vary || []);
  tbody.innerHTML = '';
  for (const path of server.varyParams.filter(offered)) {
    const now = get(path);
    const own = given.find((v) => linearPath(v.param) === path);
    const min = own ? own.min : path === 'system.damping_ratio' ? Math.min(0.01, now) : path === 'friction.static_ratio' ? 1 : now / 2;
    const max = own ? own.max : path === 'system.damping_ratio' ? 1 : path === 'friction.static_ratio' ? Math.max(1, now) : now * 2;
    const cost = own && own.cost !== undefined ? own.cost : 1;
    const id = path.replace('.', '-');
    const tr = document.createElement('tr');
    tr.dataset.path = path;
    tr.innerHTML =
      `<td><input type="checkbox" id="vary-${id}" ${own || (!given.length && path === 'system.damping_ratio') ? 'checked' : ''}></td>` +
      `<td><label for="vary-${id}">${named(path)}</label></td><td class="now">${fmt(now)}</td>` +
      `<td><input type="number" step="any" class="min" value="${fmt(min)}"></td>` +
      `<td><input type="number" step="any" class="max" value="${fmt(max)}"></td>` +
      `<td><input type="number" step="any" class="cost" value="${cost}"></td>`;
    tbody.appendChild(tr);
  }
}

// A relative change as the CLI's design table writes it: a signed percentage to 2 decimals.
function percent(change) {
  const text = (100 * change).toFixed(2);
  return `${text.startsWith('-') ? '' : '+'}${text}%`;
}

async function runDesign() {
  const vary = [];
  for (const tr of $('vary').querySelectorAll('tbody tr')) {
    if (!tr.querySelector('input[type=checkbox]').checked) continue;
    vary.push({
      param: named(tr.dataset.path),
      min: Number(tr.querySelector('.min').value),
      max: Number(tr.querySelector('.max').value),
      cost: Number(tr.querySelector('.cost').value),
    });
  }
  const problem = body();
  problem.design = Object.assign({}, problem.design || {}, { margin: Number($('margin').value), vary });
  const out = $('design-answer');
  out.textContent = 'running…';
  try {
    const a = await api('/api/design', problem);
    const changes = (a.changes || []).map((c) =>
      `<tr><td>${c.param}</td><td>${fmt(c.old)}</td><td>${fmt(c.new)}</td><td>${percent(c.relative_change)}</td><td>${fmt(c.cost, 3)}</td></tr>`);
    const alternatives = (a.alternatives || []).map((c) =>
      `<tr><td>${c.param}</td><td>${fmt(c.new)}</td><td>${fmt(c.margin, 3)}</td><td>${fmt(c.cost, 3)}</td><td>${c.status}</td></tr>`);
    out.innerHTML =
      `<p id="design-status">status <b>${a.status}</b>, cost ${fmt(a.cost, 4)}, margin ${fmt(a.margin, 4)}, checked at ${a.checked.points} point(s)</p>` +
      `<h3>Changes</h3><table id="design-changes"><thead><tr><th>parameter</th><th>now</th><th>new</th><th>relative change</th><th>cost</th></tr></thead><tbody>${changes.join('') || '<tr><td colspan="5">none needed</td></tr>'}</tbody></table>` +
      (alternatives.length ? `<h3>One parameter alone</h3><table><thead><tr><th>parameter</th><th>new</th><th>margin</th><th>cost</th><th>status</th></tr></thead><tbody>${alternatives.join('')}</tbody></table>` : '') +
      (a.status === 'optimal' && changes.length ? '<button id="apply-design" type="button">apply these changes</button>' : '');
    out.dataset.shown = 'yes';
    const apply = $('apply-design');
    if (apply) {
      apply.addEventListener('click', () => {
        for (const c of a.changes) set(linearPath(c.param), c.new);
        showSliders();
        buildVary();
        changed();
      });
    }
  } catch (e) {
    out.textContent = e.message;
  }
}

// ---------------------------------------------------------------------------------------------
// Downloads.

function download(name, type, text) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

async function downloadAs(path, name, type, note) {
  $('download-status').textContent = note;
  try {
    download(name, type, await api(path, body(), 'text'));
    $('download-status').textContent = '';
  } catch (e) {
    $('download-status').textContent = e.message;
  }
}

// ---------------------------------------------------------------------------------------------

async function getJson(path) {
  const response = await fetch(path);
  if (!response.ok) throw new Error(`${path}: HTTP ${response.status}`);
  return response.json();
}

// The required margin: the problem's design.margin, or OFFERED_MARGIN when it sets none
// (0 where its requirement is a tolerable stick, design.max_sticking_time, which takes none).
function offerMargin() {
  const design = state.problem.design || {};
  const asked = design.margin;
  const tolerable = design.max_sticking_time;
  $('margin').value = asked !== undefined ? asked : tolerable !== undefined ? 0 : OFFERED_MARGIN;
  $('margin-source').textContent = asked !== undefined
    ? "the problem's design.margin"
    : tolerable !== undefined
      ? `the problem's requirement is design.max_sticking_time = ${tolerable} s, which takes margin 0`
      : `the problem sets no design.margin: ${OFFERED_MARGIN} is offered, a little clear of the stick-slip` +
        ' boundary (margin 0), where the least damping would leave the design on the edge';
  $('margin').addEventListener('change', () => {
    $('margin-source').textContent = asked !== undefined
      ? `your own (the problem's design.margin is ${asked})`
      : 'your own (the problem sets no design.margin)';
  });
}

// The page's own text (index.html's, a block's) about a rotating load: its views, damper
// placements and margin.
function nameRotary() {
  $('view').querySelector('option[value=position]').textContent = words().position;
  $('view').querySelector('option[value=spring]').textContent = 'spring torque k(Ωt − θ)';
  $('damper').querySelector('option[value=drive]').textContent = 'drive (between the drive and the load)';
  $('damper').querySelector('option[value=ground]').textContent = 'ground (between the load and the frame)';
  $('margin-symbol').innerHTML = 'ω<sub>min</sub>/Ω';
}

async function start() {
  const [problem, schema, metrics, units] = await Promise.all(
    [getJson('/api/problem'), getJson('/api/schema'), getJson('/api/metrics'), getJson('/api/units')]);
  readSchema(schema);
  server.metrics = metrics;
  state.units = problem.system && problem.system.units === 'rotary' ? 'rotary' : 'linear';
  server.names = units[state.units];
  state.problem = problem;
  normalise();
  state.start = JSON.parse(JSON.stringify(state.problem));
  $('risk-readout').hidden = !hasUncertainty();
  if (state.units === 'rotary') nameRotary();
  $('title').textContent = state.problem.title || '';
  // A motor drive is simulated numerically under every friction model.
  $('model').innerHTML = server.models.map((m) =>
    `<option value="${m.name}" title="${escapeHtml(m.description.replace(/`/g, ''))}">${m.name} (${m.exact && !hasMotor() ? 'exact' : 'numerical'})</option>`).join('');
  $('model').value = model();
  $('damper').value = state.problem.system.damper;
  if (hasMotor()) {
    // The spring's far end is the motor's angle, which the series does not carry: no
    // spring-force view. A fourth panel, the motor's torque, takes the room of one more.
    $('view').querySelector('option[value=spring]').remove();
    $('response').style.height = '540px';
  }
  offerMargin();
  buildSliders();
  buildVary();
  for (const select of [$('map-x'), $('map-y')]) {
    select.innerHTML = server.mapAxes.filter(offered).map((p) => `<option value="${p}">${named(p)}</option>`).join('');
  }
  // The problem's own [safe_region] axes where it names two the page has, else F_s/F_c and ζ,
  // the universal chart's two.
  const region = state.problem.safe_region || {};
  const asked = { x: region.x && linearPath(region.x), y: region.y && linearPath(region.y) };
  const axes = [asked.x, asked.y].every((path) => server.mapAxes.includes(path) && offered(path)) && asked.x !== asked.y
    ? [asked.x, asked.y]
    : ['friction.static_ratio', 'system.damping_ratio'];
  [$('map-x').value, $('map-y').value] = axes;
  $('model').addEventListener('change', () => setModel($('model').value));
  $('damper').addEventListener('change', () => { set('system.damper', $('damper').value); changed(); });
  $('view').addEventListener('change', drawResponse);
  $('margin').addEventListener('change', () => { refreshLeast(); refreshRisk(); refreshMap(); if (state.metrics) showMetrics(); });
  $('apply-least').addEventListener('click', () => {
    if (!state.least) return;
    set('system.damping_ratio', state.least.damping_ratio);
    placeSlider(PARAMS.find((p) => p.path === 'system.damping_ratio'));
    changed();
  });
  $('draw-map').addEventListener('click', refreshMap);
  $('run-design').addEventListener('click', runDesign);
  $('download-problem').addEventListener('click', () => downloadAs('/api/problem-file', 'problem.toml', 'application/toml', 'writing…'));
  $('download-report').addEventListener('click', () => downloadAs('/api/report', 'report.html', 'text/html', 'computing the report…'));
  window.addEventListener('resize', drawResponse);
  refreshResponse();
  refreshMap();
}

start().catch((e) => showError(e.message));
