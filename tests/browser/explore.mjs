// The browser test of `stickslip serve`: headless Chromium (the system's, no browser
// download) driven by playwright-core. It loads the page, moves the damping slider
// past the least damping and sees "stick-slip" turn to "free", measures the time from a
// slider input to the redrawn canvas, applies the least damping with its button, runs a
// design query and applies it, draws the charts, downloads the problem file and the
// report, and saves a screenshot.
//
//   node tests/browser/explore.mjs http://127.0.0.1:PORT/ docs/serve.png

import { chromium } from 'playwright-core';
import { mkdtempSync, rmSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const [url, screenshot] = process.argv.slice(2);
if (!url || !screenshot) {
  console.error('usage: node explore.mjs URL SCREENSHOT.png');
  process.exit(2);
}

const profile = mkdtempSync(join(tmpdir(), 'stickslip-chromium-'));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  acceptDownloads: true,
  viewport: { width: 1400, height: 1000 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});

let passed = 0;
let failed = 0;
async function step(name, body) {
  try {
    await body();
    passed += 1;
    console.log(`ok - ${name}`);
  } catch (e) {
    failed += 1;
    console.log(`not ok - ${name}\n  ${String(e && e.stack || e).split('\n').join('\n  ')}`);
  }
}
function check(condition, message) {
  if (!condition) throw new Error(message);
}

const page = context.pages()[0] || (await context.newPage());
const pageErrors = [];
page.on('pageerror', (e) => pageErrors.push(String(e)));
page.on('console', (m) => { if (m.type() === 'error') pageErrors.push(m.text()); });
const verdict = page.locator('#verdict');
const damping = page.locator('#slider-system-damping_ratio');
const dampingNumber = page.locator('#number-system-damping_ratio');
const waitVerdict = (text) => page.waitForFunction((t) => document.getElementById('verdict').textContent === t, text, { timeout: 15000 });
const least = () => page.evaluate(() => window.stickslip.state.least && window.stickslip.state.least.damping_ratio);

await step('the page loads on the seed sample, which sticks', async () => {
  await page.goto(url);
  await waitVerdict('stick-slip');
  check((await page.locator('#title').textContent()).includes('sample design'), 'the problem title is shown');
  await page.waitForFunction(() => window.stickslip.state.least !== null, null, { timeout: 15000 });
});

let redraws = [];
await step('moving the damping slider past the least damping turns "stick-slip" to "free"', async () => {
  const zetaStar = await least();
  check(Math.abs(zetaStar - 0.247204) < 1e-5, `least damping ${zetaStar}`);
  // Slider positions are ζ × 1000: 0.141 → 0.300 in steps, each input timed to its redraw.
  redraws = await page.evaluate(async () => {
    const slider = document.getElementById('slider-system-damping_ratio');
    const times = [];
    for (let position = 150; position <= 300; position += 5) {
      const drawn = new Promise((resolve) => window.addEventListener('stickslip:redrawn', (e) => resolve(e.detail), { once: true }));
      const started = performance.now();
      slider.value = String(position);
      slider.dispatchEvent(new Event('input', { bubbles: true }));
      await drawn;
      times.push(performance.now() - started);
    }
    return times;
  });
  await waitVerdict('free');
  check(Number(await dampingNumber.inputValue()) === 0.3, 'the number box follows the slider');
  // Below the least damping again, through Playwright's own input.
  await damping.fill('200');
  await waitVerdict('stick-slip');
});

await step('the time from a slider input to the redrawn canvas', async () => {
  const sorted = [...redraws].sort((a, b) => a - b);
  const p50 = sorted[Math.floor(sorted.length / 2)];
  const max = sorted[sorted.length - 1];
  const parts = await page.evaluate(() => window.stickslip.redraws);
  const median = (key) => parts.map((p) => p[key]).sort((a, b) => a - b)[Math.floor(parts.length / 2)];
  console.log(`  input → redraw over ${sorted.length} slider moves: p50 ${p50.toFixed(1)} ms, max ${max.toFixed(1)} ms` +
    ` (page's medians: request ${median('request').toFixed(1)} ms, drawing ${median('draw').toFixed(1)} ms)`);
  check(p50 < 50, `median input → redraw ${p50} ms (target < 50 ms)`);
});

await step('the button applies the least damping', async () => {
  const zetaStar = await least();
  await page.locator('#apply-least').click();
  await waitVerdict('free');
  check(Number(await dampingNumber.inputValue()) === zetaStar, 'the damping ratio is the least damping');
});

await step('the universal chart shows the design', async () => {
  await page.waitForSelector('#chart svg', { timeout: 15000 });
});

await step('the safe-region map is drawn over the chosen axes', async () => {
  await page.locator('#map-x').selectOption('friction.static_ratio');
  await page.locator('#map-y').selectOption('system.damping_ratio');
  await page.locator('#draw-map').click();
  await page.waitForSelector('#map svg', { timeout: 30000 });
});

await step('a design query finds the least damping as the cheapest change, and applies it', async () => {
  await dampingNumber.fill('0.1');
  await dampingNumber.dispatchEvent('change');
  await waitVerdict('stick-slip');
  await page.locator('#run-design').click();
  await page.waitForSelector('#design-status', { timeout: 30000 });
  const status = await page.locator('#design-status').textContent();
  check(status.includes('optimal'), status);
  const row = await page.locator('#design-changes tbody tr').first().textContent();
  check(row.startsWith('system.damping_ratio'), row);
  await page.locator('#apply-design').click();
  await waitVerdict('free');
  const zeta = Number(await dampingNumber.inputValue());
  const zetaStar = await least();
  check(Math.abs(zeta - zetaStar) < 1e-3 * zetaStar, `design ζ ${zeta} vs least ${zetaStar}`);
});

await step('download problem file: TOML that names the current design', async () => {
  const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#download-problem').click()]);
  const text = readFileSync(await download.path(), 'utf8');
  check(download.suggestedFilename() === 'problem.toml', download.suggestedFilename());
  check(/\[system\][^[]*damping_ratio = 0\.24/.test(text), text);
});

await step('download report: the guideline report as HTML', async () => {
  const [download] = await Promise.all([
    page.waitForEvent('download', { timeout: 60000 }),
    page.locator('#download-report').click(),
  ]);
  const text = readFileSync(await download.path(), 'utf8');
  check(text.startsWith('<!DOCTYPE html>') || text.startsWith('<!doctype html>'), text.slice(0, 80));
  check(text.includes('<svg'), 'the report has its figures inline');
});

await step('the LuGre model shows its parameters and is simulated numerically', async () => {
  const before = await page.evaluate(() => window.stickslip.redraws.length);
  await page.locator('#model').selectOption('lugre');
  await page.waitForSelector('#slider-friction-sigma0', { state: 'visible' });
  check(await page.locator('#slider-friction-stribeck_exponent').isHidden(), 'no Stribeck exponent for LuGre');
  await page.waitForFunction((n) => window.stickslip.state.metrics && window.stickslip.state.problem.friction.model === 'lugre'
    && document.getElementById('error').textContent === '' && window.stickslip.redraws.length >= n, before, { timeout: 15000 });
  await page.locator('#model').selectOption('stiction');
  await page.waitForSelector('#slider-friction-sigma0', { state: 'hidden' });
  check(!('sigma0' in (await page.evaluate(() => window.stickslip.state.problem.friction))), 'back to stiction: no LuGre keys sent');
});

await step('no error on the page', async () => {
  check((await page.locator('#error').textContent()) === '', await page.locator('#error').textContent());
  check(pageErrors.length === 0, pageErrors.join('\n'));
});

// The screenshot shows the sample design again, sticking, beside the design answer for it.
await dampingNumber.fill('0.141');
await dampingNumber.dispatchEvent('change');
await waitVerdict('stick-slip');
await page.locator('#run-design').click();
await page.waitForSelector('#design-status', { timeout: 30000 });
await step('a design answer is withdrawn when the design changes', async () => {
  const old = await page.locator('#design-changes tbody tr').first().textContent();
  check(old.includes('0.141'), `the answer starts from the current ζ: ${old}`);
  await dampingNumber.fill('0.142');
  await dampingNumber.dispatchEvent('change');
  await page.waitForFunction(() => document.querySelector('#design-answer').textContent.includes('run design again'), null, { timeout: 5000 });
  await dampingNumber.fill('0.141');
  await dampingNumber.dispatchEvent('change');
  await page.locator('#run-design').click();
  await page.waitForSelector('#design-status', { timeout: 30000 });
});
await page.waitForFunction(() => document.querySelector('#chart svg') && document.querySelector('#chart').textContent.includes('0.141'), null, { timeout: 15000 });
await page.waitForTimeout(600);
await page.evaluate(() => window.scrollTo(0, 0));
await page.screenshot({ path: screenshot, fullPage: true });
console.log(`screenshot: ${screenshot}`);
await context.close();
rmSync(profile, { recursive: true, force: true });
console.log(`browser: ${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
