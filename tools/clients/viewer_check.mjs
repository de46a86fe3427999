// Drives the page of `florigen view` in headless Chromium: loads it, plays a clip, pauses,
// scrubs, loops, edits the table and waits for the rebuilt model, breaks the table and waits
// for the error, mends it, and switches the lifecycle wind. Prints one JSON line per step behind
// FLORIGEN_RESULT; tests/viewer.rs judges them.
//   node viewer_check.mjs http://127.0.0.1:PORT/ path/to/table.json [screenshot.png]
// With --glb instead of a table (the viewer shows a built file), it loads the page, plays a clip
// and reports what the page says about the wind, which is fixed in a .glb.
import { launchChromium } from './chromium.mjs';
import fs from 'node:fs';

const [url, table, screenshot] = process.argv.slice(2);
/** Longest wait for a rebuild to reach the page, ms (a build is ~1 s; the machine may be busy). */
const REBUILD_TIMEOUT_MS = 90000;

const report = (step, fields) => console.log('FLORIGEN_RESULT ' + JSON.stringify({ step, ...fields }));
const sleep = (ms) => new Promise((ok) => setTimeout(ok, ms));
const editTable = (change) => {
  const t = JSON.parse(fs.readFileSync(table, 'utf8'));
  change(t);
  fs.writeFileSync(table, JSON.stringify(t, null, 2) + '\n');
  return Date.now();
};

const browser = await launchChromium();
const errors = [];
const foreign = [];
let failed = false;
try {
  // A small window: SwiftShader draws every pixel on the CPU (transmission draws the scene twice).
  const page = await browser.newPage({ viewport: { width: 480, height: 360 } });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  // Everything must come from the viewer (textures are blob: URLs of the page's own origin).
  page.on('request', (r) => {
    const u = r.url();
    if (!u.startsWith(url) && !u.startsWith('blob:' + url.replace(/\/$/, '')) && !u.startsWith('data:')) foreign.push(u);
  });
  const viewer = (expr) => page.evaluate(expr);
  const waitFor = (fn, arg) => page.waitForFunction(fn, arg, { timeout: REBUILD_TIMEOUT_MS, polling: 100 });
  const scrubTo = (t) => page.$eval('#scrub', (el, t) => {
    el.value = String(t);
    el.dispatchEvent(new Event('input'));
  }, t);

  await page.goto(url);
  await waitFor(() => window.viewer && window.viewer.modelVersion >= 1);
  report('load', {
    clips: await viewer(() => window.viewer.clips),
    options: await page.$$eval('#clip option', (os) => os.map((o) => o.value)),
    title: await page.textContent('#title'),
  });

  if (table === '--glb') {
    await page.click('#play');
    await sleep(500);
    report('glb', {
      note: await page.textContent('#note'), disabled: await page.isDisabled('#wind'),
      playing: await viewer(() => window.viewer.playing), time: await viewer(() => window.viewer.time),
    });
    throw 'done';
  }

  // Play: a fall clip from its start; the petals leave their places.
  await page.selectOption('#clip', 'fall_breeze');
  await scrubTo(0);
  await page.click('#play');
  const t0 = await viewer(() => window.viewer.time);
  const p0 = await viewer(() => window.viewer.positions('petal.'));
  await sleep(2000);
  const t1 = await viewer(() => window.viewer.time);
  const p1 = await viewer(() => window.viewer.positions('petal.'));
  const moved = Math.max(...Object.keys(p0).map((k) => Math.hypot(...p0[k].map((v, i) => v - p1[k][i]))));
  report('play', { clip: await viewer(() => window.viewer.clip), t0, t1, petals: Object.keys(p0).length, moved });

  await page.click('#pause');
  const ta = await viewer(() => window.viewer.time);
  await sleep(500);
  report('pause', { ta, tb: await viewer(() => window.viewer.time), playing: await viewer(() => window.viewer.playing) });

  await scrubTo(1.25);
  report('scrub', { time: await viewer(() => window.viewer.time) });

  // Loop on: playing past the end wraps; loop off: it stops at the end.
  const duration = (await viewer(() => window.viewer.clips)).find((c) => c.name === 'fall_breeze').duration;
  const from = duration - 0.3;
  const looped = {};
  for (const loop of [true, false]) {
    await page.click('#pause');
    await page.setChecked('#loop', loop);
    await scrubTo(from);
    await page.click('#play');
    await sleep(1200);
    looped[loop ? 'on' : 'off'] = { time: await viewer(() => window.viewer.time), playing: await viewer(() => window.viewer.playing) };
  }
  report('loop', { duration, from, ...looped });

  // Edit: the top stem segment grows by 10 cm; the flower rises with it once the page reloads.
  // Measured at the start of `bloom`, where nothing sways, so the rise is the geometry's alone:
  // a swaying clip draws the flower within its keys' tolerance (1 mm) of the simulated pose,
  // and two stems of other lengths sway differently.
  await page.selectOption('#clip', 'bloom');
  await scrubTo(0);
  const flowerY = async () => (await viewer(() => window.viewer.positions('flower')))['flower'][1];
  const before = { version: await viewer(() => window.viewer.modelVersion), y: await flowerY() };
  const original = fs.readFileSync(table, 'utf8');
  let saved = editTable((t) => { t.stem.segments[4].height_m += 0.1; });
  await waitFor((v) => window.viewer.modelVersion > v, before.version);
  report('edit', {
    dy: (await flowerY()) - before.y, latency_ms: Date.now() - saved,
    clip: await viewer(() => window.viewer.clip), version: await viewer(() => window.viewer.modelVersion),
  });

  // Break: a negative segment height; the page shows the error and keeps the last model.
  const version = await viewer(() => window.viewer.modelVersion);
  saved = editTable((t) => { t.stem.segments[0].height_m = -0.1; });
  await waitFor(() => document.querySelector('#error').textContent.includes('stem.segments[0].height_m'));
  report('break', {
    error: await page.textContent('#error'), latency_ms: Date.now() - saved,
    visible: await page.isVisible('#error'), version: await viewer(() => window.viewer.modelVersion), before: version,
  });
  if (screenshot) await page.screenshot({ path: screenshot.replace(/\.png$/, '-error.png') });

  // Mend: the original table again; the error goes and a new model comes.
  fs.writeFileSync(table, original);
  await waitFor((v) => window.viewer.modelVersion > v && !document.querySelector('#error').classList.contains('shown'), version);
  report('mend', { error: await page.textContent('#error'), dy: (await flowerY()) - before.y });

  // Wind: the lifecycle is rebuilt in calm air.
  const mended = await viewer(() => window.viewer.modelVersion);
  await page.selectOption('#wind', 'calm');
  await waitFor((v) => window.viewer.modelVersion > v && window.viewer.status.wind === 'calm', mended);
  report('wind', { wind: await viewer(() => window.viewer.status.wind), disabled: await page.isDisabled('#wind') });
  if (screenshot) {
    await page.selectOption('#clip', 'bloom');
    await scrubTo(1e3);
    await sleep(300);
    await page.screenshot({ path: screenshot });
  }
} catch (e) {
  if (e !== 'done') {
    failed = true;
    errors.push(String(e));
  }
} finally {
  report('end', { errors, foreign });
  await browser.close();
}
process.exit(failed ? 1 : 0);
