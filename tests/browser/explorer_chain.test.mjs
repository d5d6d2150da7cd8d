// The explorer of a chain (`dec serve --params params/two-link.json`) in a real browser:
// Debian's chromium driven headless by playwright-core. The expected verdict and margins
// come from `dec stability --params params/two-link.json` run beside it.
//
//   DEC=target/debug/dec node --test tests/browser/explorer_chain.test.mjs
//
// SCREENSHOT_CHAIN=FILE keeps the screenshot (1400 × 1000) after the hip's K_d move
// (default: a temporary file); docs/explorer/explorer-chain.png is made so. CHART_N sets
// the chart's points per axis (default 10: the debug build decides a cell in ~10 ms).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));
const DEC = resolve(process.env.DEC || join(here, '..', '..', 'target', 'debug', 'dec'));
const TWO_LINK = resolve(here, '..', '..', 'params', 'two-link.json');
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const CHART_N = process.env.CHART_N || '10';
const FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

let server, base, context, profile;

function cli(...args) {
  return JSON.parse(execFileSync(DEC, args, { encoding: 'utf8' }));
}

// Six significant digits, as the page prints the margins.
function sig(v) {
  const m = Math.floor(Math.log10(Math.abs(v)));
  return v.toFixed(Math.max(0, 5 - m)).replace(/0+$/, '').replace(/\.$/, '');
}

before(async () => {
  server = spawn(DEC, ['serve', '--params', TWO_LINK, '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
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
  profile = mkdtempSync(join(tmpdir(), 'dec-chromium-chain-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM, headless: true, args: FLAGS,
    viewport: { width: 1400, height: 1000 },
  });
  context.setDefaultTimeout(180000);
});

after(async () => {
  if (context) await context.close();
  if (server) server.kill();
  if (profile) rmSync(profile, { recursive: true, force: true });
});

async function text(page, selector) {
  return (await page.locator(selector).textContent()).trim();
}

async function setField(page, id, value) {
  const input = page.locator('#input-' + id);
  await input.fill(String(value));
  await input.dispatchEvent('change');
}

async function marker(page) {
  await page.waitForFunction(() => {
    const c = document.getElementById('chart');
    return c.querySelector('g.markers') && !c.classList.contains('pending');
  });
  return page.locator('#chart g.markers').first().innerHTML();
}

test('a chain shows one gain pair per joint and follows them as dec stability does', async () => {
  const report = cli('stability', '--params', TWO_LINK);
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', e => errors.push(e.message));
  // Prts80 at Δ = 0.05 s (a 4 s cycle) keeps the period map of a debug build at seconds.
  await page.goto(base + '?joint=hip&sequence=prts80&state_duration=0.05&chart_n=' + CHART_N);
  // One K_p/K_d pair per joint, named by the joint; no single-link gain or body field.
  for (const joint of report.joints) {
    for (const f of ['kp', 'kd', 'dead_band', 'leak_rate', 'fraction']) await page.waitForSelector('#input-' + f + '-' + joint);
  }
  assert.equal(await page.locator('#input-kp').count(), 0);
  assert.equal(await page.locator('#input-mass').count(), 0);
  assert.match(await text(page, '#control-kd-hip label'), /K_?d.*hip/);
  await page.waitForFunction(() => document.querySelector('#roots svg') && document.getElementById('regime-inside'));
  assert.equal(await text(page, '#verdict'), report.verdict);
  assert.equal(await text(page, '#reason'), report.verdict_reason);
  assert.equal(await text(page, '#margin'),
    'inside ' + sig(report.delay_margin.inside.delay) + ' s, outside ' + sig(report.delay_margin.outside.delay) + ' s');
  for (const regime of ['inside', 'outside']) {
    assert.equal(await text(page, '#regime-' + regime + ' .regime-verdict'), report.regimes[regime].verdict);
    assert.ok((await text(page, '#regime-' + regime)).includes(report.regimes[regime].verdict_reason));
  }
  // Both regimes' rightmost roots are drawn.
  const drawn = await page.locator('#roots svg circle, #roots svg rect[width="8"]').count();
  assert.equal(drawn, report.regimes.inside.rightmost_roots.length + report.regimes.outside.rightmost_roots.length);
  // The FRF of the preset (an upper dead band) is dec frf's period map at the page's one
  // default amplitude, 1°: one line per output, one point per bin, named in the legend.
  const frf = cli('frf', '--params', TWO_LINK, '--stimulus', 'prts:prts80:0.05', '--peak-to-peak', '1deg');
  assert.equal(frf.method, 'period_map');
  await page.waitForFunction(() => document.querySelector('#frf svg polyline') && !document.getElementById('frf').classList.contains('pending'));
  assert.equal(await page.locator('#frf .message').count(), 0);
  const outputs = Object.entries(frf.amplitudes[0].outputs);
  // One gain line and one phase line per output, one point per bin.
  for (const panel of ['gain', 'phase']) {
    const lines = page.locator('#frf svg polyline.' + panel);
    assert.equal(await lines.count(), outputs.length, panel);
    for (let i = 0; i < outputs.length; i++) {
      const points = (await lines.nth(i).getAttribute('points')).trim().split(/\s+/);
      assert.equal(points.length, outputs[i][1].bins.length, panel);
      assert.ok(points.every(p => p.split(',').every(v => Number.isFinite(Number(v)))));
    }
  }
  // The phase is unwrapped: neighbouring bins of an output differ by less than 180°, and
  // each line's first bin is on the principal branch (the drawn y of −180°…180° is
  // not checked in pixels: the page's own phases are compared with dec frf's).
  const drawnPhases = await page.evaluate(() => window.lastChainPhases);
  assert.equal(drawnPhases.length, outputs.length);
  for (let i = 0; i < outputs.length; i++) {
    const bins = outputs[i][1].bins;
    const drawn = drawnPhases[i];
    assert.ok(drawn[0] > -180 && drawn[0] <= 180, String(drawn[0]));
    for (let k = 0; k < bins.length; k++) {
      const cli = Math.atan2(bins[k].im, bins[k].re) * 180 / Math.PI;
      const turns = (drawn[k] - cli) / 360;
      assert.ok(Math.abs(turns - Math.round(turns)) < 1e-9, `${outputs[i][0]} bin ${k}: ${drawn[k]} vs ${cli}`);
      if (k > 0) assert.ok(Math.abs(drawn[k] - drawn[k - 1]) <= 180, `${outputs[i][0]} jumps at bin ${k}`);
    }
  }
  const legend = await page.locator('#frf svg text').allTextContents();
  for (const [name] of outputs) assert.ok(legend.includes(name), name);
  const orbit = frf.amplitudes[0].orbit;
  assert.ok((await text(page, '#frf')).includes('by the period map: ' + orbit.newton_steps + ' Newton step(s), ' + orbit.gmres_iterations + ' GMRES'));
  await page.waitForFunction(() => document.querySelector('#response svg'));

  const before = await marker(page);
  await setField(page, 'kd-hip', -30);
  await page.waitForFunction(old => {
    const g = document.querySelector('#chart g.markers');
    return g && g.innerHTML !== old && !document.getElementById('chart').classList.contains('pending');
  }, before);
  assert.notEqual(await marker(page), before);
  assert.match(page.url(), /kd\.hip=-30/);
  // The verdict is dec stability's for the file with the hip's K_d moved.
  const edited = JSON.parse(readFileSync(TWO_LINK, 'utf8'));
  edited.joints[1].controller.kd = -30;
  const file = join(profile, 'moved.json');
  writeFileSync(file, JSON.stringify(edited));
  const moved = cli('stability', '--params', file);
  await page.waitForFunction(v => !document.querySelector('#roots.pending') && document.getElementById('verdict').textContent === v, moved.verdict);
  assert.equal(await text(page, '#reason'), moved.verdict_reason);
  await page.waitForFunction(() => document.getElementById('busy').hidden && !document.querySelector('.pending'));
  const shot = process.env.SCREENSHOT_CHAIN || join(profile, 'explorer-chain.png');
  await page.screenshot({ path: shot });
  assert.ok(statSync(shot).size > 10000);
  assert.deepEqual(errors, []);
  await page.close();
});

test('a bad per-joint value in the URL is shown in the page, naming the field', async () => {
  const page = await context.newPage();
  const reply = await page.goto(base + '?kp.hip=1e300');
  assert.equal(reply.status(), 400);
  await page.waitForFunction(() => /^kp\.hip: /.test(document.getElementById('error').textContent));
  await page.close();
});
