// The browser test of `stickslip serve`: headless Chromium (the system's, no browser
// download) driven by playwright-core. It loads the page (its models, parameters and
// metrics read from the server, the safe region drawn at once), checks that a 1200 px
// window needs no sideways scrolling, moves the damping slider past the least damping
// and sees "stick-slip" turn to "free", measures the time from a slider input to the
// redrawn canvas, applies the least damping at the offered margin with its button, runs
// a design query and applies it, draws the charts, downloads the problem file and the
// report, and saves a screenshot. Given a second server's address, one serving a problem
// driven by a motor, it checks the motor's page too: its sliders, both speeds and the
// motor torque in the time response, the drive-train metrics. Given a third, one serving a
// problem in rotary units (the drill string), it checks that the page speaks them: its
// labels, metric units and plot panels, the keys it posts and the server's messages. Given a
// fourth, one serving a problem with [uncertainty] (the slideway's risk), it checks the
// probability readout: the server's answer for the file, unmoved by a drawn parameter's slider,
// moved by another's (the seed sample's page has no such readout).
//
//   node tests/browser/explore.mjs http://127.0.0.1:PORT/ docs/serve.png [MOTOR_URL [ROTARY_URL [RISK_URL]]]

import { chromium } from 'playwright-core';
import { mkdtempSync, rmSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const [url, screenshot, motorUrl, rotaryUrl, riskUrl] = process.argv.slice(2);
if (!url || !screenshot) {
  console.error('usage: node explore.mjs URL SCREENSHOT.png [MOTOR_URL [ROTARY_URL [RISK_URL]]]');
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

await step("the models, the map's axes and the metrics are the server's", async () => {
  const schema = await (await fetch(new URL('/api/schema', url))).json();
  const metrics = await (await fetch(new URL('/api/metrics', url))).json();
  const models = await page.locator('#model option').evaluateAll((options) => options.map((o) => o.value));
  check(JSON.stringify(models) === JSON.stringify(schema.$defs.FrictionModel.oneOf.map((m) => m.const)), `models ${models}`);
  const axes = await page.locator('#map-x option').evaluateAll((options) => options.map((o) => o.value));
  check(axes.length >= 6 && axes.every((a) => schema.$defs.SafeRegionSpec.properties.x.enum.includes(a)), `map axes ${axes}`);
  // The ideal drive's page offers no motor: no motor slider, map axis or design row.
  check(axes.every((a) => !a.startsWith('drive.')), `map axes ${axes}`);
  check(await page.locator('#vary tbody tr[data-path^="drive."]').count() === 0, 'no motor parameter in the design table');
  check(await page.locator('#slider-drive-kp').isHidden(), 'no motor gain slider');
  // Every metric of the answer, in the server's order; the drive train's are not in it.
  const answered = await page.evaluate(() => Object.keys(window.stickslip.state.metrics));
  const expected = metrics.filter((m) => answered.includes(m.name)).map((m) => `metric-${m.name}`);
  const rows = await page.locator('#metrics tbody tr').evaluateAll((trs) => trs.map((tr) => tr.id));
  check(JSON.stringify(rows) === JSON.stringify(expected) && !rows.includes('metric-severity'), `metric rows ${rows}`);
  check(await page.locator('#metric-frequency .unit').textContent() === 'Hz', 'units are the server\'s');
});

await step('the safe region is drawn on load, over F_s/F_c and ζ', async () => {
  await page.waitForSelector('#map svg', { timeout: 30000 });
  check(await page.locator('#map-x').inputValue() === 'friction.static_ratio', 'x is F_s/F_c');
  check(await page.locator('#map-y').inputValue() === 'system.damping_ratio', 'y is ζ');
});

await step('a 1200 px window scrolls no sideways and shows the draw button', async () => {
  await page.setViewportSize({ width: 1200, height: 1000 });
  const layout = await page.evaluate(() => ({
    scroll: document.documentElement.scrollWidth,
    width: document.documentElement.clientWidth,
    draw: document.getElementById('draw-map').getBoundingClientRect().right,
  }));
  await page.setViewportSize({ width: 1400, height: 1000 });
  check(layout.scroll <= layout.width, `the page is ${layout.scroll} px wide in a ${layout.width} px window`);
  check(layout.draw <= layout.width, `the draw button ends at ${layout.draw} px`);
});

await step('without a design.margin the page offers a small margin and says so', async () => {
  check(Number(await page.locator('#margin').inputValue()) === 0.05, await page.locator('#margin').inputValue());
  check((await page.locator('#margin-source').textContent()).includes('sets no design.margin'), await page.locator('#margin-source').textContent());
});

await step('without [uncertainty] there is no probability readout, and no /api/risk is asked', async () => {
  check(await page.locator('#risk-readout').isHidden(), 'the probability readout is hidden');
  check(await page.evaluate(() => window.stickslip.state.risk) === null, 'no risk answer');
});

let redraws = [];
await step('moving the damping slider past the least damping turns "stick-slip" to "free"', async () => {
  const zetaStar = await least();
  // As `stickslip min-damping problems/seed-sample.toml --margin 0.05`.
  check(Math.abs(zetaStar - 0.2569135) < 1e-6, `least damping ${zetaStar}`);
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

await step('the button applies the least damping, which leaves the offered margin', async () => {
  const zetaStar = await least();
  await page.locator('#apply-least').click();
  await waitVerdict('free');
  check(Number(await dampingNumber.inputValue()) === zetaStar, 'the damping ratio is the least damping');
  await page.waitForFunction((z) => window.stickslip.state.problem.system.damping_ratio === z && window.stickslip.state.inputAt === null, zetaStar);
  const margin = await page.evaluate(() => window.stickslip.state.metrics.velocity_margin);
  check(Math.abs(margin - 0.05) < 1e-6, `velocity margin ${margin} at the least damping`);
});

await step('a velocity amplitude below the resolution of v is shown as 0', async () => {
  // The free oscillation decays for 200 s: the exact amplitude is some 1e-31 m/s.
  const amplitude = await page.evaluate(() => window.stickslip.state.metrics.velocity_amplitude);
  check(amplitude > 0 && amplitude < 1e-20, `the engine's amplitude ${amplitude}`);
  const shown = await page.locator('#metric-velocity_amplitude td').first().textContent();
  check(shown === '0', `velocity amplitude shown as ${shown}`);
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
  // The relative change as the CLI's design table writes it (+156.91%), not as a fraction.
  const change = await page.locator('#design-changes tbody tr td').nth(3).textContent();
  const zetaNew = Number(await page.locator('#design-changes tbody tr td').nth(2).textContent());
  check(/^\+\d+\.\d\d%$/.test(change) && Math.abs(Number(change.slice(1, -1)) - 100 * (zetaNew / 0.1 - 1)) < 0.05, `relative change ${change}`);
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
  check(/\[system\][^[]*damping_ratio = 0\.25/.test(text), text);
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

await step('the universal chart of the stiction model marks no Stribeck design', async () => {
  await page.locator('#model').selectOption('stribeck');
  await page.waitForSelector('#chart-note', { timeout: 15000 });
  check(await page.locator('#chart svg').count() === 0, 'no chart with "this design" for a Stribeck design');
  check((await page.locator('#chart-note').textContent()).includes('does not describe a stribeck design'), await page.locator('#chart-note').textContent());
  await page.locator('#model').selectOption('stiction');
  await page.waitForSelector('#chart svg', { timeout: 15000 });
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

if (motorUrl) {
  const motor = await context.newPage();
  motor.on('pageerror', (e) => pageErrors.push(String(e)));
  motor.on('console', (m) => { if (m.type() === 'error') pageErrors.push(m.text()); });
  const series = () => motor.evaluate(() => window.stickslip.state.series);
  await step('a motor drive shows its gains and inertia as sliders, both speeds and its torque', async () => {
    await motor.goto(motorUrl);
    await motor.waitForFunction(() => window.stickslip.state.series !== null, null, { timeout: 15000 });
    for (const key of ['inertia', 'kp', 'ki']) {
      check(await motor.locator(`#slider-drive-${key}`).isVisible(), `a slider for drive.${key}`);
    }
    const problem = await motor.evaluate(() => window.stickslip.state.problem.drive);
    check(Number(await motor.locator('#number-drive-kp').inputValue()) === problem.kp, 'the k_p box shows the problem\'s');
    const s = await series();
    check(Array.isArray(s.motor_speed) && s.motor_speed.length === s.t.length, 'the series has the motor speed');
    check(Array.isArray(s.motor_torque) && s.motor_torque.length === s.t.length, 'the series has the motor torque');
    check(await motor.locator('#view option[value=spring]').count() === 0, 'no spring view: the far end is the motor');
    check(await motor.locator('#model option[value=stiction]').textContent() === 'stiction (numerical)', 'a motor is simulated numerically');
    for (const name of ['severity', 'motor_speed_amplitude', 'peak_motor_torque', 'sliding_mode_damping']) {
      check(await motor.locator(`#metric-${name}`).count() === 1, `the ${name} row`);
    }
    const axes = await motor.locator('#map-x option').evaluateAll((options) => options.map((o) => o.value));
    check(['drive.kp', 'drive.ki', 'drive.inertia'].every((a) => axes.includes(a)), `map axes ${axes}`);
    check(await motor.locator('#vary tbody tr[data-path="drive.kp"]').count() === 1, 'k_p in the design table');
    await motor.waitForSelector('#chart-note', { timeout: 15000 });
    check((await motor.locator('#chart-note').textContent()).includes('motor'), 'the chart says it is the ideal drive\'s');
  });
  await step('moving the k_p slider simulates the motor with the new gain', async () => {
    const before = await series();
    const slider = motor.locator('#slider-drive-kp');
    const drawn = motor.evaluate(() => new Promise((resolve) => window.addEventListener('stickslip:redrawn', resolve, { once: true })));
    await slider.fill('200');
    await drawn;
    await motor.waitForFunction(() => window.stickslip.state.inputAt === null, null, { timeout: 15000 });
    const kp = await motor.evaluate(() => window.stickslip.state.problem.drive.kp);
    check(kp !== 60 && Number(await motor.locator('#number-drive-kp').inputValue()) === kp, `k_p ${kp}`);
    const after = await series();
    check(JSON.stringify(after.motor_torque) !== JSON.stringify(before.motor_torque), 'a new motor torque');
    check(await motor.locator('#error').textContent() === '', await motor.locator('#error').textContent());
  });
  if (process.env.MOTOR_SCREENSHOT) await motor.screenshot({ path: process.env.MOTOR_SCREENSHOT, fullPage: true });
  await step('no error on the motor page', async () => {
    check(pageErrors.length === 0, pageErrors.join('\n'));
  });
}
if (rotaryUrl) {
  const rotary = await context.newPage();
  const rotaryErrors = [];
  // While a bad value is sent on purpose, the browser's report of its 400 is expected.
  let refusing = false;
  rotary.on('pageerror', (e) => rotaryErrors.push(String(e)));
  rotary.on('console', (m) => {
    if (m.type() === 'error' && !(refusing && m.text().includes('status of 400'))) rotaryErrors.push(m.text());
  });
  const labels = () => rotary.locator('#sliders .slider-row:not([hidden]) label').allTextContents();
  const answered = () => rotary.waitForFunction(() => window.stickslip.state.inputAt === null, null, { timeout: 15000 });
  await step('a rotary problem (the drill string) is labelled in its units', async () => {
    await rotary.goto(rotaryUrl);
    await rotary.waitForFunction(() => window.stickslip.state.metrics !== null, null, { timeout: 15000 });
    const shown = await labels();
    for (const label of ['inertia J (kg·m²)', 'torsional stiffness k (N·m/rad)', 'drive speed Ω (rad/s)',
      'kinetic friction torque T_c (N·m)', 'Stribeck speed ω_s (rad/s)', 'viscous friction σ_v (N·m·s/rad)',
      'motor inertia J_m (kg·m²)', 'speed-loop gain k_p (N·m·s/rad)', 'integral gain k_i (N·m/rad)']) {
      check(shown.includes(label), `a slider "${label}" in ${shown.join(' | ')}`);
    }
    check(shown.every((l) => !/\((kg|N|m\/s|N\/m|N·s\/m)\)|mass|coefficient/.test(l)), `no linear label: ${shown.join(' | ')}`);
    // 40 rpm, the file's set-point, on the drive-speed slider in rad/s.
    const speed = Number(await rotary.locator('#number-system-drive_velocity').inputValue());
    check(Math.abs(speed - 40 * 2 * Math.PI / 60) < 1e-12, `drive speed ${speed} rad/s`);
    for (const [metric, unit] of [['peak_velocity', 'rad/s'], ['motor_speed_amplitude', 'rad/s'], ['peak_motor_torque', 'N·m'], ['period', 's']]) {
      const text = await rotary.locator(`#metric-${metric} .unit`).textContent();
      check(text === unit, `${metric} in ${text}`);
    }
    const panels = await rotary.evaluate(() => window.stickslip.panels.map((p) => [p.label, ...p.names].join(' ')));
    check(JSON.stringify(panels) === JSON.stringify(['angle θ (rad)', 'speed (rad/s): load ω motor ω_m', 'friction torque (N·m)', 'motor torque τ (N·m)']),
      `panels ${panels}`);
    await rotary.waitForFunction(() => document.getElementById('least').textContent.includes('gives'), null, { timeout: 15000 });
    const least = await rotary.locator('#least').textContent();
    check(least.includes('N·m·s/rad') && !least.includes('N·s/m'), least);
    const axes = await rotary.locator('#map-x option').allTextContents();
    check(axes.includes('system.inertia') && axes.includes('drive.kp') && !axes.includes('system.mass'), `map axes ${axes}`);
    const rows = await rotary.locator('#vary tbody label').allTextContents();
    check(rows.includes('system.inertia') && rows.includes('system.drive_speed') && !rows.includes('system.mass'), `design rows ${rows}`);
    const system = await rotary.evaluate(() => window.stickslip.state.problem.system);
    check('inertia' in system && !('mass' in system) && system.units === 'rotary', `the page holds ${JSON.stringify(system)}`);
  });
  await step('the drill string\'s controller map is drawn in its units', async () => {
    // The map over k_p and k_i takes the command line some 14 s: the server is given time for it.
    await rotary.waitForSelector('#map svg', { timeout: 120000 });
    const map = await rotary.locator('#map svg').textContent();
    check(map.includes('N·m·s/rad') && map.includes('N·m/rad') && !map.includes('N·s/m'), map.slice(0, 300));
  });
  await step('the drill string\'s motor speed curve is drawn', async () => {
    // Pixels of the motor speed's colour in the speed panel (the second) of the canvas.
    const drawn = await rotary.evaluate(() => {
      const panel = window.stickslip.panels[1];
      const canvas = document.getElementById('response');
      const scale = canvas.height / canvas.clientHeight;
      const top = Math.round(panel.top * scale);
      const rows = Math.round(panel.height * scale);
      const pixels = canvas.getContext('2d').getImageData(0, top, canvas.width, rows).data;
      const hex = panel.colours[panel.names.indexOf('motor ω_m')];
      const [r, g, b] = [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
      let count = 0;
      for (let i = 0; i < pixels.length; i += 4) {
        if (Math.abs(pixels[i] - r) + Math.abs(pixels[i + 1] - g) + Math.abs(pixels[i + 2] - b) < 30 && pixels[i + 3] > 200) count += 1;
      }
      return count;
    });
    check(drawn > 200, `${drawn} pixels of the motor speed in the speed panel`);
  });
  await step('moving the k_p slider on the drill string changes the answer', async () => {
    const before = await rotary.evaluate(() => JSON.stringify(window.stickslip.state.metrics));
    await rotary.locator('#slider-drive-kp').fill('200');
    await rotary.waitForFunction((b) => JSON.stringify(window.stickslip.state.metrics) !== b, before, { timeout: 15000 });
    await answered();
    const kp = await rotary.evaluate(() => window.stickslip.state.problem.drive.kp);
    check(kp !== 38000 && Number(await rotary.locator('#number-drive-kp').inputValue()) === kp, `k_p ${kp}`);
    check(await rotary.locator('#error').textContent() === '', await rotary.locator('#error').textContent());
  });
  await step('a bad inertia is refused by its rotary key and unit', async () => {
    const inertia = rotary.locator('#number-system-mass');
    const was = await inertia.inputValue();
    refusing = true;
    await inertia.fill('-1');
    await inertia.dispatchEvent('change');
    await rotary.waitForFunction(() => document.getElementById('error').textContent !== '', null, { timeout: 15000 });
    const message = await rotary.locator('#error').textContent();
    check(message.startsWith('system.inertia = -1') && message.includes('(kg·m²)') && !message.includes('mass'), message);
    await inertia.fill(was);
    await inertia.dispatchEvent('change');
    await rotary.waitForFunction(() => document.getElementById('error').textContent === '', null, { timeout: 15000 });
    // The least damping, asked for once the value rests, is answered for the restored design
    // (refused for the bad one, it is null until then).
    await rotary.waitForFunction(() => window.stickslip.state.least !== null, null, { timeout: 30000 });
    // A least damping or map of the bad value sent before the restore (after 120 and 400 ms of
    // rest) has been refused by now.
    await rotary.waitForTimeout(1000);
    refusing = false;
  });
  if (process.env.ROTARY_SCREENSHOT) await rotary.screenshot({ path: process.env.ROTARY_SCREENSHOT, fullPage: true });
  await step('no error on the rotary page', async () => {
    check(rotaryErrors.length === 0, rotaryErrors.join('\n'));
  });
}
if (riskUrl) {
  const risk = await context.newPage();
  const riskErrors = [];
  risk.on('pageerror', (e) => riskErrors.push(String(e)));
  risk.on('console', (m) => { if (m.type() === 'error') riskErrors.push(m.text()); });
  const answer = () => risk.evaluate(() => window.stickslip.state.risk);
  // The next risk answer after `move`, once the page has asked for it.
  const next = async (move) => {
    await risk.evaluate(() => { window.riskBefore = window.stickslip.state.risk; });
    await move();
    await risk.waitForFunction(() => window.stickslip.state.risk !== null && window.stickslip.state.risk !== window.riskBefore, null, { timeout: 30000 });
    return answer();
  };
  const setNumber = async (id, value) => {
    await risk.locator(id).fill(String(value));
    await risk.locator(id).dispatchEvent('change');
  };
  let first = null;
  await step('a problem with [uncertainty] shows the probability of missing its margin, the server\'s for the file', async () => {
    await risk.goto(riskUrl);
    await risk.waitForFunction(() => window.stickslip.state.risk !== null, null, { timeout: 30000 });
    check(await risk.locator('#risk-readout').isVisible(), 'the probability readout is shown');
    first = await answer();
    const problem = await (await fetch(new URL('/api/problem', riskUrl))).json();
    const direct = await (await fetch(new URL('/api/risk', riskUrl), {
      method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(problem),
    })).json();
    check(first.probability === direct.probability, `page ${first.probability}, the file's ${direct.probability}`);
    const text = await risk.locator('#risk').textContent();
    check(text.startsWith('probability of a velocity margin at or below 0.1') && text.includes('(95 %')
      && text.includes(`${first.samples} lines, boundary method`), text);
    check((await risk.locator('#risk-note').textContent()).includes('friction coefficient μ, F_s / F_c'), await risk.locator('#risk-note').textContent());
  });
  await step("a drawn parameter's slider does not move the probability; the damping's does", async () => {
    const drawnMoved = await next(() => setNumber('#number-friction-mu', 0.05));
    check(drawnMoved.probability === first.probability, `μ slider: ${drawnMoved.probability} vs ${first.probability}`);
    const dampingMoved = await next(() => setNumber('#number-system-damping_ratio', 0.34));
    check(dampingMoved.probability > first.probability, `ζ = 0.34 (below the file's 0.36): ${dampingMoved.probability} vs ${first.probability}`);
  });
  await step('no error on the risk page', async () => {
    check(riskErrors.length === 0, riskErrors.join('\n'));
  });
}
await context.close();
rmSync(profile, { recursive: true, force: true });
console.log(`browser: ${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
