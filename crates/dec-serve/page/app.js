// The explorer's page: controls built from /api/fields, the state in the URL, one fetch
// per view (aborted when a newer change comes), every number from the server's JSON.
'use strict';

const GROUPS = [
  ['Controller', ['kp', 'kd', 'delay']],
  ['Sensory and gravity compensation', ['dead_band', 'leak_rate', 'fraction']],
  ['Body', ['mass', 'com_height', 'inertia']],
  ['Stimulus', ['stimulus', 'sequence', 'state_duration', 'ptp_deg', 'sine_deg', 'sine_hz', 'step_deg_s', 't_end']],
  ['Chart', ['chart_n', 'kp_min', 'kp_max', 'kd_min', 'kd_max']],
];
const VIEWS = ['stability', 'chart', 'response', 'frf', 'score'];
const CLIENT = 'page-' + Math.random().toString(36).slice(2, 12);

let fields = {};          // name -> spec with default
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

// The slider's practical range (typed values may go to the field's whole range).
function sliderRange(spec) {
  const d = Number(spec.default);
  switch (spec.name) {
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
  div.id = 'control-' + spec.name;
  const label = document.createElement('label');
  label.innerHTML = markup(spec.label);
  label.htmlFor = 'input-' + spec.name;
  div.appendChild(label);
  const row = document.createElement('div');
  row.className = 'row';
  const current = values[spec.name] !== undefined ? values[spec.name] : spec.default;
  if (spec.kind === 'choice') {
    const select = document.createElement('select');
    select.id = 'input-' + spec.name;
    select.name = spec.name;
    for (const o of spec.options) {
      const opt = document.createElement('option');
      opt.value = o; opt.textContent = o;
      select.appendChild(opt);
    }
    select.value = current;
    select.addEventListener('change', () => set(spec.name, select.value));
    row.appendChild(select);
  } else {
    const number = document.createElement('input');
    number.type = 'number';
    number.id = 'input-' + spec.name;
    number.name = spec.name;
    number.step = 'any';
    number.value = current === null || current === undefined ? '' : current;
    if (spec.kind === 'number' && spec.name !== 'chart_n' && !spec.name.match(/_(min|max)$/)) {
      const [lo, hi] = sliderRange(spec);
      const range = document.createElement('input');
      range.type = 'range';
      range.id = 'slider-' + spec.name;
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
        const c = document.getElementById('control-' + body.field);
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

function renderStability(report) {
  const v = document.getElementById('verdict');
  v.textContent = report.verdict;
  v.className = report.verdict;
  document.getElementById('reason').textContent = report.verdict_reason;
  const d = report.delay_analysis;
  document.getElementById('margin').textContent = d && d.margin
    ? sig(d.margin.delay) + ' s' : 'none' + (d ? ' (' + d.margin_note + ')' : '');
  const roots = d && d.rightmost_roots && d.rightmost_roots.length ? d.rightmost_roots : report.eigenvalues;
  drawRoots(roots, d ? d.delay : 0);
}

// The rightmost roots in the complex plane (Okabe-Ito blue markers, the imaginary axis black).
function drawRoots(roots, delay) {
  const W = 420, H = 300, L = 62, R = 14, T = 14, B = 46;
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
  for (const r of roots) s += `<circle cx="${sx(r.re)}" cy="${sy(r.im)}" r="4.5" fill="#0072B2"><title>${sig(r.re)} ${r.im < 0 ? '−' : '+'} ${sig(Math.abs(r.im))}i</title></circle>`;
  s += `<text x="${(L + W - R) / 2}" y="${H - 8}" text-anchor="middle">Re λ (1/s)</text>`;
  s += `<text transform="translate(14 ${(T + H - B) / 2}) rotate(-90)" text-anchor="middle">Im λ (rad/s)</text>`;
  s += '</svg>';
  const el = document.getElementById('roots');
  el.innerHTML = s;
  const cap = document.createElement('p');
  cap.className = 'reason';
  cap.textContent = (delay > 0 ? 'roots of q(λ) at τ = ' + sig(delay) + ' s' : 'eigenvalues of A (τ = 0)')
    + '; dashed: the imaginary axis';
  el.appendChild(cap);
}

function renderSvg(view, el) { el.innerHTML = view.svg; }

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
  for (const [id, file] of [['dl-params', 'params.json'], ['dl-csv', 'response.csv'], ['dl-chart', 'chart.svg'], ['dl-response', 'response.svg'], ['dl-frf', 'frf.svg']]) {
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
  fetchView('frf', renderSvg, 'frf');
  if (loadedReference) fetchView('score', renderScore, 'score', Object.assign({}, values, { reference: loadedReference }));
  else if (referenceLoaded) fetchView('score', renderScore, 'score');
  else message(document.getElementById('score'), 'no reference loaded: load one here or start the explorer with --reference REF.json');
}

async function start() {
  const reply = await fetch('/api/fields');
  const body = await reply.json();
  referenceLoaded = body.reference;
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
