// The explorer of `dec serve` in a real browser: Debian's chromium driven headless by
// playwright-core (no browser download). The expected verdicts and margins come from
// `dec stability` run beside it, so the page is checked against the CLI.
//
//   DEC=target/debug/dec node --test tests/browser/explorer.test.mjs
//
// SCREENSHOT=FILE keeps the screenshot of the viewport (1400 × 1000) after the K_d^a move
// (default: a temporary file); docs/explorer/explorer.png is made so.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));
const DEC = resolve(process.env.DEC || join(here, '..', '..', 'target', 'debug', 'dec'));
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

let server, base, context, profile;

function cli(...args) {
  return JSON.parse(execFileSync(DEC, args, { encoding: 'utf8' }));
}

// Six significant digits, as the page prints the margin.
function sig(v) {
  const m = Math.floor(Math.log10(Math.abs(v)));
  return v.toFixed(Math.max(0, 5 - m)).replace(/0+$/, '').replace(/\.$/, '');
}

before(async () => {
  server = spawn(DEC, ['serve', '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
  base = await new Promise((ok, fail) => {
    let text = '';
    server.stdout.on('data', d => {
      text += d;
      const m = text.match(/http:\/\/127\.0\.0\.1:\d+\//);
      if (m) ok(m[0]);
    });
    server.on('exit', code => fail(new Error('dec serve exited with ' + code)));
    setTimeout(() => fail(new Error('dec serve printed no address')), 20000);
  });
  profile = mkdtempSync(join(tmpdir(), 'dec-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM, headless: true, args: FLAGS,
    viewport: { width: 1400, height: 1000 },
  });
});

after(async () => {
  if (context) await context.close();
  if (server) server.kill();
  if (profile) rmSync(profile, { recursive: true, force: true });
});

async function text(page, selector) {
  return (await page.locator(selector).textContent()).trim();
}

async function setField(page, name, value) {
  const input = page.locator('#input-' + name);
  await input.fill(String(value));
  await input.dispatchEvent('change');
}

// The figure's first marker group (the current gains) as drawn.
async function marker(page) {
  await page.waitForFunction(() => {
    const c = document.getElementById('chart');
    return c.querySelector('g.markers') && !c.classList.contains('pending');
  });
  return page.locator('#chart g.markers').first().innerHTML();
}

test('the page follows the controls as dec stability does', async () => {
  const human = cli('stability');
  const delayed = cli('stability', '--delay', '0.15');
  assert.equal(delayed.verdict, 'unstable');
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', e => errors.push(e.message));
  await page.goto(base);
  await page.waitForSelector('#input-delay');
  await page.waitForFunction(() => document.querySelector('#roots svg'));
  assert.equal(await text(page, '#verdict'), human.verdict);
  assert.equal(await text(page, '#margin'), sig(human.delay_analysis.margin.delay) + ' s');

  await setField(page, 'delay', 0.15);
  await page.waitForFunction(() => document.getElementById('verdict').textContent === 'unstable');
  assert.equal(await text(page, '#margin'), '0.108237 s');
  assert.equal(await text(page, '#margin'), sig(delayed.delay_analysis.margin.delay) + ' s');
  assert.equal(await text(page, '#reason'), delayed.verdict_reason);
  assert.match(page.url(), /[?&]delay=0\.15(&|$)/);
  // Above the margin the FRF has no steady state: the view says so instead of a figure.
  await page.waitForFunction(() => document.querySelector('#frf .message'));
  assert.match(await text(page, '#frf'), /no periodic steady state/);

  const before = await marker(page);
  await setField(page, 'kd', -600);
  await page.waitForFunction(old => {
    const g = document.querySelector('#chart g.markers');
    return g && g.innerHTML !== old && !document.getElementById('chart').classList.contains('pending');
  }, before);
  const moved = await marker(page);
  assert.notEqual(moved, before);
  assert.match(page.url(), /kd=-600/);
  await page.waitForFunction(() => document.querySelector('#response svg') && document.querySelector('#roots svg'));
  // Every view answered: the progress indicator is gone.
  await page.waitForFunction(() => document.getElementById('busy').hidden && !document.querySelector('.pending'));
  const shot = process.env.SCREENSHOT || join(profile, 'explorer.png');
  await page.screenshot({ path: shot });
  assert.ok(statSync(shot).size > 10000);
  assert.deepEqual(errors, []);
  await page.close();
});

test('a bad value in the URL is shown in the page, naming the field', async () => {
  const page = await context.newPage();
  const reply = await page.goto(base + '?kp=1e300');
  assert.equal(reply.status(), 400);
  // Rendered by the server, then again by the script from the JSON endpoints' 400.
  await page.waitForFunction(() => /^kp: /.test(document.getElementById('error').textContent)
    && document.querySelector('#chart .message'));
  assert.match(await text(page, '#error'), /^kp: .*outside/);
  assert.match(await text(page, '#chart'), /^kp: /);
  await page.close();
});

test('chromium --dump-dom sees the delayed verdict without any interaction', () => {
  const dir = mkdtempSync(join(tmpdir(), 'dec-dump-'));
  try {
    const dom = execFileSync(CHROMIUM, [...FLAGS, '--user-data-dir=' + dir, '--dump-dom', base + '?delay=0.15'],
      { encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'], timeout: 60000 });
    assert.match(dom, /id="verdict"[^>]*>unstable</);
    assert.match(dom, /id="margin"[^>]*>0\.108237 s</);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('a reference loaded in the page scores the model as dec likeness does', async () => {
  // The mean is the human preset's own FRF (1 deg p-p), Σ⁻¹ = I / 0.1²: D = 0 there.
  const bins = cli('frf', '--peak-to-peak', '1deg').amplitudes[0].bins;
  const n = bins.length;
  const inverse = Array.from({ length: 2 * n }, (_, i) => Array.from({ length: 2 * n }, (_, j) => (i === j ? 100 : 0)));
  const dir = mkdtempSync(join(tmpdir(), 'dec-ref-'));
  try {
    const file = join(dir, 'reference.json');
    writeFileSync(file, JSON.stringify({
      frequencies_hz: bins.map(b => b.frequency_hz),
      mean: { re: bins.map(b => b.re), im: bins.map(b => b.im) },
      inverse_covariance: inverse,
    }));
    const page = await context.newPage();
    await page.goto(base + '?kd=-900');
    await page.waitForSelector('#input-kd');
    await page.setInputFiles('#reference-file', file);
    await page.waitForFunction(() => /^D = /.test(document.getElementById('score').textContent));
    const params = join(dir, 'params.json');
    const human = cli('stability').parameters;
    const p = { body: human.body, passive: human.passive, gravity_compensation: human.gravity_compensation,
      sensory: human.sensory, controller: { kp: human.controller.kp, kd: -900 } };
    writeFileSync(params, JSON.stringify(p));
    const expected = cli('likeness', '--params', params, '--reference', file, '--stimulus', 'prts:peterka242:0.25', '--peak-to-peak', '1deg');
    assert.match(await text(page, '#score'), new RegExp('^D = ' + sig(expected.score).replace('.', '\\.') + ' '));
    await setField(page, 'kd', -1000);
    await page.waitForFunction(() => /^D = 0 /.test(document.getElementById('score').textContent));
    await page.close();
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
