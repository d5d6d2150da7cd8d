// The explorer's page: controls built from /api/fields, the state in the URL, one fetch
// per view (aborted when a newer change comes), every number from the server's JSON.
'use strict';

let GROUPS = [
  ['Controller', ['kp', 'kd', 'delay']],
  ['Sensory and gravity compensation', ['dead_band', 'leak_rate', 'fraction']],
  ['Body', ['mass', 'com_height', 'inertia']],
  ['Stimulus', ['stimulus', 'sequence', 'state_duration', 'ptp_deg', 'sine_deg', 'sine_hz', 'step_deg_s', 't_end', 'frf_deg']],
  ['Chart', ['chart_n', 'kp_min', 'kp_max', 'kd_min', 'kd_max']],
];
const VIEWS = ['stability', 'chart', 'response', 'frf', 'score'];
const CLIENT = 'page-' + Math.random().toString(36).slice(2, 12);

let fields = {};          // name -> spec with default
let chainMode = false;    // a chain file: one gain pair per joint (fields NAME.JOINT)
let values = {};          // name -> current text (only fields the user or URL set)
let referenceLoaded = false;
const running = {};       // view -> AbortController
let timer = null;

// Six significant digits, as the CLI's reports (dec_plot::reproduce::sig).
function sig(v) {
  if (v === 0) return '0';
  const m = Math.floor(Math.log10(Math.abs(v)));
  if (m >= -4 && m < 6) {
    let t = v.toFixed(Math.max(0, 5 - m));
    if (t.includes('.')) t = t.replace(/0+$/, '').replace(/\.$/, '');
    return t;
  }
  return v.toExponential(5);
}

// A label's sub- and superscripts: K_p^a -> K<sub>p</sub><sup>a</sup>.
function markup(text) {
  return text.replace(/&/g, '&amp;').replace(/</g, '&lt;')
    .replace(/_([A-Za-z0-9]+)/g, '<sub>$1</sub>').replace(/\^([A-Za-z0-9]+)/g, '<sup>$1</sup>');
}

// An element id for a field name (a chain's `kd.hip` -> `kd-hip`).
function idOf(name) { return name.replace(/[^A-Za-z0-9_-]/g, '-'); }

// The slider's practical range (typed values may go to the field's whole range).
function sliderRange(spec) {
  const d = Number(spec.default);
  switch (spec.base || spec.name) {
    case 'kp': case 'kd': { const s = Math.max(Math.abs(d), 100); return [-2.5 * s, 0.5 * s]; }
    case 'delay': return [0, 0.4];
    case 'dead_band': return [0, Math.max(0.02, 3 * d)];
    case 'leak_rate': return [0, Math.max(0.1, 3 * d)];
    case 'fraction': return [0, 1.5];
    case 'state_duration': return [0.05, 1];
    case 'ptp_deg': case 'sine_deg': return [0.1, 10];
    case 'sine_hz': return [0.02, 2];
    case 'step_deg_s': return [-10, 10];
    case 't_end': return [1, 120];
    default: return d > 0 ? [d / 4, 3 * d] : [spec.min, spec.max];
  }
}

function queryString() {
  const p = new URLSearchParams();
  for (const [k, v] of Object.entries(values)) p.set(k, v);
  return p.toString();
}

function control(spec) {
  const div = document.createElement('div');
  div.className = 'control';
  div.id = 'control-' + idOf(spec.name);
  const label = document.createElement('label');
  label.innerHTML = markup(spec.label);
  label.htmlFor = 'input-' + idOf(spec.name);
  div.appendChild(label);
  const row = document.createElement('div');
  row.className = 'row';
  const current = values[spec.name] !== undefined ? values[spec.name] : spec.default;
  if (spec.kind === 'choice') {
    const select = document.createElement('select');
    select.id = 'input-' + idOf(spec.name);
    select.name = spec.name;
    for (const o of spec.options) {
      const opt = document.createElement('option');
      opt.value = o; opt.textContent = o;
      select.appendChild(opt);
    }
    select.value = current;
    select.addEventListener('change', () => set(spec.name, select.value));
    row.appendChild(select);
  } else if (spec.kind === 'list') {
    // A comma-separated list of numbers (the FRF's amplitudes), typed.
    const text = document.createElement('input');
    text.type = 'text';
    text.id = 'input-' + idOf(spec.name);
    text.name = spec.name;
    text.size = 14;
    text.value = current === null || current === undefined ? '' : current;
    text.addEventListener('change', () => set(spec.name, text.value.replace(/\s+/g, '')));
    row.appendChild(text);
    const unit = document.createElement('span');
    unit.className = 'unit';
    unit.textContent = spec.unit + ' (at most ' + spec.max_items + ')';
    row.appendChild(unit);
  } else {
    const number = document.createElement('input');
    number.type = 'number';
    number.id = 'input-' + idOf(spec.name);
    number.name = spec.name;
    number.step = 'any';
    number.value = current === null || current === undefined ? '' : current;
    if (spec.kind === 'number' && spec.name !== 'chart_n' && !spec.name.match(/_(min|max)$/)) {
      const [lo, hi] = sliderRange(spec);
      const range = document.createElement('input');
      range.type = 'range';
      range.id = 'slider-' + idOf(spec.name);
      range.min = lo; range.max = hi; range.step = (hi - lo) / 400;
      range.value = number.value;
      range.addEventListener('input', () => {
        number.value = Number(range.value).toPrecision(6).replace(/\.?0+$/, '');
        set(spec.name, number.value);
      });
      number.addEventListener('input', () => { range.value = number.value; });
      row.appendChild(range);
    }
    number.addEventListener('change', () => set(spec.name, number.value));
    row.appendChild(number);
    const unit = document.createElement('span');
    unit.className = 'unit';
    unit.textContent = spec.unit;
    row.appendChild(unit);
  }
  div.appendChild(row);
  return div;
}

// Only the chosen stimulus's own fields are shown (the PRTS's also set the FRF and score).
const STIMULUS_FIELDS = { sine: ['sine_deg', 'sine_hz'], step: ['step_deg_s'] };
function showStimulusFields() {
  const kind = values.stimulus || (fields.stimulus && fields.stimulus.default) || 'prts';
  for (const [k, names] of Object.entries(STIMULUS_FIELDS)) {
    for (const n of names) {
      const c = document.getElementById('control-' + n);
      if (c) c.hidden = k !== kind;
    }
  }
}

function set(name, text) {
  const spec = fields[name];
  if (text === '' || String(spec.default) === String(text)) delete values[name];
  else values[name] = text;
  const q = queryString();
  history.replaceState(null, '', q ? '/?' + q : '/');
  showStimulusFields();
  clearTimeout(timer);
  timer = setTimeout(update, 30);
}

function showError(text) { document.getElementById('error').textContent = text || ''; }

function message(el, text) {
  el.innerHTML = '';
  const p = document.createElement('p');
  p.className = 'message';
  p.textContent = text;
  el.appendChild(p);
}

function busy() {
  const n = Object.keys(running).length;
  document.getElementById('busy').hidden = n === 0;
}

let loadedReference = null;  // a reference file the page loaded, sent with each score request

async function fetchView(view, render, target, post) {
  if (running[view]) running[view].abort();
  const controller = new AbortController();
  running[view] = controller;
  const el = document.getElementById(target);
  el.classList.add('pending');
  const shown = setTimeout(busy, 100);
  try {
    const reply = post
      ? await fetch('/api/' + view, {
        method: 'POST', body: JSON.stringify(post), signal: controller.signal,
        headers: { 'X-Dec-Client': CLIENT, 'Content-Type': 'application/json' },
      })
      : await fetch('/api/' + view + '?' + queryString(), {
        headers: { 'X-Dec-Client': CLIENT }, signal: controller.signal,
      });
    if (reply.status === 409) return;  // superseded by this page's newer request
    const body = await reply.json();
    if (running[view] !== controller) return;
    if (!reply.ok) {
      message(el, body.error || ('HTTP ' + reply.status));
      if (reply.status === 400) {
        showError(body.error);
        const c = document.getElementById('control-' + idOf(body.field || ''));
        if (c) c.classList.add('bad');
      }
      return view === 'stability' ? false : undefined;
    }
    render(body, el);
    return true;
  } catch (e) {
    if (e.name !== 'AbortError') message(el, 'no answer from the server: ' + e.message);
  } finally {
    clearTimeout(shown);
    if (running[view] === controller) {
      delete running[view];
      el.classList.remove('pending');
    }
    busy();
  }
}

// A chain's report: the combined verdict, each regime's verdict and reason, the delay
// margin and the rightmost roots of each regime.
function renderChainStability(report) {
  const v = document.getElementById('verdict');
  v.textContent = report.verdict;
  v.className = report.verdict;
  document.getElementById('reason').textContent = report.verdict_reason;
  const m = x => (x ? sig(x.delay) + ' s' : 'none');
  document.getElementById('margin').textContent =
    'inside ' + m(report.delay_margin.inside) + ', outside ' + m(report.delay_margin.outside);
  const r = document.getElementById('regimes');
  r.innerHTML = '';
  for (const name of ['inside', 'outside']) {
    const g = report.regimes[name];
    const p = document.createElement('div');
    p.id = 'regime-' + name;
    p.className = 'reason';
    p.innerHTML = '<strong>' + name + '</strong> (c = ' + g.compensation + '): <span class="regime-verdict">'
      + g.verdict + '</span>, ' + (g.unstable_root_count === null ? 'count undecided' : g.unstable_root_count + ' unstable roots') + '. ';
    p.appendChild(document.createTextNode(g.verdict_reason));
    r.appendChild(p);
  }
  drawRoots([
    { label: 'inside (c = 0)', colour: '#0072B2', shape: 'circle', roots: report.regimes.inside.rightmost_roots },
    { label: 'outside (c = 1)', colour: '#E69F00', shape: 'square', roots: report.regimes.outside.rightmost_roots },
  ], 'the rightmost roots of each regime at τ = ' + report.delays.map(sig).join(', ') + ' s');
}

function renderStability(report) {
  if (report.regimes) return renderChainStability(report);
  const v = document.getElementById('verdict');
  v.textContent = report.verdict;
  v.className = report.verdict;
  document.getElementById('reason').textContent = report.verdict_reason;
  const d = report.delay_analysis;
  document.getElementById('margin').textContent = d && d.margin
    ? sig(d.margin.delay) + ' s' : 'none' + (d ? ' (' + d.margin_note + ')' : '');
  const roots = d && d.rightmost_roots && d.rightmost_roots.length ? d.rightmost_roots : report.eigenvalues;
  const delay = d ? d.delay : 0;
  drawRoots([{ label: '', colour: '#0072B2', shape: 'circle', roots }],
    delay > 0 ? 'roots of q(λ) at τ = ' + sig(delay) + ' s' : 'eigenvalues of A (τ = 0)');
}

// The rightmost roots in the complex plane (Okabe-Ito markers, one set per regime for a
// chain; the imaginary axis black, dashed). `sets`: [{label, colour, shape, roots}].
function drawRoots(sets, caption) {
  const W = 420, H = 300, L = 62, R = 14, T = 14, B = 46;
  const roots = sets.flatMap(x => x.roots);
  const re = roots.map(r => r.re), im = roots.map(r => r.im);
  let x0 = Math.min(-1, ...re), x1 = Math.max(1, ...re);
  let y0 = Math.min(-1, ...im), y1 = Math.max(1, ...im);
  const px = (x1 - x0) * 0.08, py = (y1 - y0) * 0.08;
  x0 -= px; x1 += px; y0 -= py; y1 += py;
  const sx = x => L + (x - x0) / (x1 - x0) * (W - L - R);
  const sy = y => H - B - (y - y0) / (y1 - y0) * (H - T - B);
  const ticks = (a, b) => {
    const raw = (b - a) / 5, p = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map(m => m * p).find(s => s >= raw);
    const out = [];
    for (let t = Math.ceil(a / step) * step; t <= b + 1e-12; t += step) out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
    return [out, step];
  };
  const fmt = (t, step) => t.toFixed(Math.max(0, -Math.floor(Math.log10(step))));
  let s = `<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 ${W} ${H}" font-size="12">`;
  s += `<rect x="${L}" y="${T}" width="${W - L - R}" height="${H - T - B}" fill="#fff" stroke="#000"/>`;
  const [xt, xs] = ticks(x0, x1), [yt, ys] = ticks(y0, y1);
  for (const t of xt) s += `<line x1="${sx(t)}" x2="${sx(t)}" y1="${T}" y2="${H - B}" stroke="#DDDDDD"/><text x="${sx(t)}" y="${H - B + 15}" text-anchor="middle">${fmt(t, xs)}</text>`;
  for (const t of yt) s += `<line x1="${L}" x2="${W - R}" y1="${sy(t)}" y2="${sy(t)}" stroke="#DDDDDD"/><text x="${L - 5}" y="${sy(t) + 4}" text-anchor="end">${fmt(t, ys)}</text>`;
  if (x0 < 0 && x1 > 0) s += `<line x1="${sx(0)}" x2="${sx(0)}" y1="${T}" y2="${H - B}" stroke="#000" stroke-dasharray="5 3"/>`;
  for (const set of sets) {
    for (const r of set.roots) {
      const title = `<title>${set.label ? set.label + ': ' : ''}${sig(r.re)} ${r.im < 0 ? '−' : '+'} ${sig(Math.abs(r.im))}i</title>`;
      s += set.shape === 'square'
        ? `<rect x="${sx(r.re) - 4}" y="${sy(r.im) - 4}" width="8" height="8" fill="none" stroke="${set.colour}" stroke-width="2">${title}</rect>`
        : `<circle cx="${sx(r.re)}" cy="${sy(r.im)}" r="4.5" fill="${set.colour}">${title}</circle>`;
    }
  }
  s += `<text x="${(L + W - R) / 2}" y="${H - 8}" text-anchor="middle">Re λ (1/s)</text>`;
  s += `<text transform="translate(14 ${(T + H - B) / 2}) rotate(-90)" text-anchor="middle">Im λ (rad/s)</text>`;
  s += '</svg>';
  const el = document.getElementById('roots');
  el.innerHTML = s;
  const cap = document.createElement('p');
  cap.className = 'reason';
  const legend = sets.filter(x => x.label).map(x => (x.shape === 'square' ? '□ ' : '● ') + x.label).join(', ');
  cap.textContent = caption + (legend ? '; ' + legend : '') + '; dashed: the imaginary axis';
  el.appendChild(cap);
}

function renderSvg(view, el) { el.innerHTML = view.svg; }

// A chain's FRF (dec frf --params chain.json's JSON) at the 1° peak-to-peak PRTS, drawn
// from the numbers as the field draws an FRF: the gain of each segment's angle and of the
// COM per unit tilt (log-log) above its phase (degrees, linear) on a shared frequency axis.
// Each output's phase is unwrapped along frequency and put on the branch where its lowest
// frequency lies in (−180°, 180°].
function renderChainFrf(frf, el) {
  const amp = frf.amplitudes.find(a => Math.abs(a.peak_to_peak * 180 / Math.PI - 1) < 1e-9) || frf.amplitudes[0];
  const colours = ['#0072B2', '#E69F00', '#009E73', '#CC79A7', '#56B4E9', '#D55E00'];
  const outputs = Object.entries(amp.outputs);
  const gains = outputs.map(([, o]) => o.bins.map(b => [b.frequency_hz, Math.hypot(b.re, b.im)]));
  const phases = outputs.map(([, o]) => {
    const out = [];
    let last = null;
    for (const b of o.bins) {
      let deg = Math.atan2(b.im, b.re) * 180 / Math.PI;
      if (last !== null) deg += 360 * Math.round((last - deg) / 360);
      out.push([b.frequency_hz, deg]);
      last = deg;
    }
    const shift = out.length ? 360 * Math.round(-out[0][1] / 360) : 0;
    return out.map(([f, d]) => [f, d + shift]);
  });
  // The drawn phases, for the browser test to compare with dec frf's numbers.
  window.lastChainPhases = phases.map(line => line.map(p => p[1]));
  const all = gains.flat().filter(p => p[1] > 0);
  const W = 640, H = 460, L = 62, R = 170, T = 14, B = 46, GAP = 20;
  const panel = (H - T - B - GAP) / 2;
  const gTop = T, gBottom = T + panel, pTop = gBottom + GAP, pBottom = H - B;
  const lx0 = Math.log10(Math.min(...all.map(p => p[0]))), lx1 = Math.log10(Math.max(...all.map(p => p[0])));
  const lg0 = Math.floor(Math.log10(Math.min(...all.map(p => p[1])))), lg1 = Math.ceil(Math.log10(Math.max(...all.map(p => p[1]))));
  const degs = phases.flat().map(p => p[1]);
  const d0 = 90 * Math.floor(Math.min(...degs) / 90), d1 = 90 * Math.ceil(Math.max(...degs) / 90);
  const sx = f => L + (Math.log10(f) - lx0) / (lx1 - lx0 || 1) * (W - L - R);
  const sg = g => gBottom - (Math.log10(g) - lg0) / (lg1 - lg0 || 1) * panel;
  const sp = d => pBottom - (d - d0) / (d1 - d0 || 1) * panel;
  let s = `<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 ${W} ${H}" font-size="12">`;
  // Plain frequency ticks at 1, 2 and 5 of each decade (0.05, 0.1, 0.2, 0.5, 1, 2 Hz).
  const fTicks = [];
  for (let e = Math.floor(lx0) - 1; e <= Math.ceil(lx1); e++) {
    for (const m of [1, 2, 5]) {
      const f = Number((m * 10 ** e).toPrecision(1));
      const lf = Math.log10(f);
      if (lf >= lx0 - 1e-9 && lf <= lx1 + 1e-9) fTicks.push(f);
    }
  }
  for (const [top, bottom] of [[gTop, gBottom], [pTop, pBottom]]) {
    s += `<rect x="${L}" y="${top}" width="${W - L - R}" height="${bottom - top}" fill="#fff" stroke="#000"/>`;
    for (const f of fTicks) s += `<line x1="${sx(f)}" x2="${sx(f)}" y1="${top}" y2="${bottom}" stroke="#DDDDDD"/>`;
  }
  for (const f of fTicks) s += `<text x="${sx(f)}" y="${H - B + 15}" text-anchor="middle">${sig(f)}</text>`;
  for (let e = lg0; e <= lg1; e++) s += `<line x1="${L}" x2="${W - R}" y1="${sg(10 ** e)}" y2="${sg(10 ** e)}" stroke="#DDDDDD"/><text x="${L - 5}" y="${sg(10 ** e) + 4}" text-anchor="end">${sig(10 ** e)}</text>`;
  const step = (d1 - d0) > 360 ? 180 : 90;
  for (let d = Math.ceil(d0 / step) * step; d <= d1; d += step) s += `<line x1="${L}" x2="${W - R}" y1="${sp(d)}" y2="${sp(d)}" stroke="#DDDDDD"/><text x="${L - 5}" y="${sp(d) + 4}" text-anchor="end">${String(d).replace('-', '−')}</text>`;
  outputs.forEach(([name], i) => {
    const c = colours[i % colours.length];
    const dash = i % 2 ? ' stroke-dasharray="6 3"' : '';
    s += `<polyline class="gain" fill="none" stroke="${c}" stroke-width="2"${dash} points="${gains[i].filter(p => p[1] > 0).map(p => sx(p[0]) + ',' + sg(p[1])).join(' ')}"/>`;
    s += `<polyline class="phase" fill="none" stroke="${c}" stroke-width="2"${dash} points="${phases[i].map(p => sx(p[0]) + ',' + sp(p[1])).join(' ')}"/>`;
    s += `<line x1="${W - R + 12}" x2="${W - R + 34}" y1="${T + 12 + 18 * i}" y2="${T + 12 + 18 * i}" stroke="${c}" stroke-width="2"${dash}/><text x="${W - R + 40}" y="${T + 16 + 18 * i}">${name}</text>`;
  });
  s += `<text x="${(L + W - R) / 2}" y="${H - 8}" text-anchor="middle">frequency (Hz)</text>`;
  s += `<text transform="translate(14 ${(gTop + gBottom) / 2}) rotate(-90)" text-anchor="middle">gain (rad/rad)</text>`;
  s += `<text transform="translate(14 ${(pTop + pBottom) / 2}) rotate(-90)" text-anchor="middle">phase (deg)</text></svg>`;
  el.innerHTML = s;
  const cap = document.createElement('p');
  cap.className = 'reason';
  const orbit = amp.orbit
    ? '; by the period map: ' + amp.orbit.newton_steps + ' Newton step(s), ' + amp.orbit.gmres_iterations
      + ' GMRES iteration(s), residual ' + sig(amp.orbit.residual)
    : '; in closed form';
  cap.textContent = 'gain and phase of each angle per unit tilt, PRTS ' + sig(amp.peak_to_peak * 180 / Math.PI)
    + '° peak-to-peak (bins of dec frf --params' + orbit + '; ' + frf.amplitudes.length + ' amplitude(s) computed)';
  el.appendChild(cap);
}

function renderScore(score, el) {
  el.innerHTML = '';
  const p = document.createElement('p');
  p.innerHTML = 'D = <strong>' + sig(score.score) + '</strong> (Mahalanobis distance from the reference; 0 is the group mean)';
  el.appendChild(p);
  const table = document.createElement('table');
  table.className = 'score';
  table.innerHTML = '<tr><td>bin (Hz)</td><td>share of D²</td></tr>' + score.bins.map(b =>
    `<tr><td>${sig(b.frequency_hz)}</td><td>${sig(b.contribution)}</td></tr>`).join('');
  el.appendChild(table);
}

function downloads() {
  const q = queryString();
  const suffix = q ? '?' + q : '';
  for (const [id, file] of [['dl-params', 'params.json'], ['dl-csv', 'response.csv'], ['dl-chart', 'chart.svg'], ['dl-response', 'response.svg'], ['dl-frf', chainMode ? 'frf.json' : 'frf.svg']]) {
    document.getElementById(id).href = '/download/' + file + suffix;
  }
}

async function update() {
  showError('');
  for (const c of document.querySelectorAll('.control.bad')) c.classList.remove('bad');
  downloads();
  fetchView('stability', renderStability, 'roots');
  fetchView('chart', renderSvg, 'chart');
  fetchView('response', renderSvg, 'response');
  fetchView('frf', chainMode ? renderChainFrf : renderSvg, 'frf');
  if (chainMode) fetchView('score', renderScore, 'score');
  else if (loadedReference) fetchView('score', renderScore, 'score', Object.assign({}, values, { reference: loadedReference }));
  else if (referenceLoaded) fetchView('score', renderScore, 'score');
  else message(document.getElementById('score'), 'no reference loaded: load one here or start the explorer with --reference REF.json');
}

async function start() {
  const reply = await fetch('/api/fields');
  const body = await reply.json();
  referenceLoaded = body.reference;
  if (body.mode === 'chain') {
    chainMode = true;
    GROUPS = body.groups;
    document.body.classList.add('chain');
    document.getElementById('frf-title').textContent = 'FRF per segment';
    document.getElementById('chart-title').textContent = 'Stability chart over one joint\'s gains at the current delay';
    document.getElementById('reference-file').closest('label').hidden = true;
    document.getElementById('dl-frf').textContent = 'FRF JSON';
  }
  for (const f of body.fields) fields[f.name] = f;
  for (const [k, v] of new URLSearchParams(location.search)) if (fields[k]) values[k] = v;
  const form = document.getElementById('controls');
  for (const [title, names] of GROUPS) {
    const set = document.createElement('fieldset');
    const legend = document.createElement('legend');
    legend.textContent = title;
    set.appendChild(legend);
    for (const n of names) if (fields[n]) set.appendChild(control(fields[n]));
    form.appendChild(set);
  }
  showStimulusFields();
  update();
}

document.getElementById('reference-file').addEventListener('change', async e => {
  const file = e.target.files[0];
  if (!file) return;
  try {
    loadedReference = JSON.parse(await file.text());
  } catch (err) {
    loadedReference = null;
    message(document.getElementById('score'), 'reference: ' + file.name + ' is not JSON: ' + err.message);
    return;
  }
  update();
});

start().catch(e => showError('the page could not start: ' + e.message));
