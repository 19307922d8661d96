// SPDX-License-Identifier: BSD-3-Clause
// Navigation in a browser without WebGL, as Chromium runs on a machine without a GPU (no SwiftShader
// fallback, the page composited in software): the page reads the CT itself and draws its views with
// Canvas 2D; they follow the tip, the window changes them, and a covered pointer is drawn nowhere.
// Planning, which needs NiiVue's WebGL, says so plainly.
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { artifacts, check, env, failed, finish, openBrowser, openViewer, pointerPixelsWhen, serve, shot } from './harness.mjs';

const repo = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const ct = join(env('IGNAV_TEST_DATA_DIR'), 'lego_phantom_ct');
const { child, info } = await serve(['navigate', '--ct', ct, '--plan', join(repo, 'data', 'demo', 'lego_plan.mrk.json'), '--tracker', 'sim',
                                     '--igtl-port', '-1', '--exit-after', '150', '--quiet']);
const browser = await openBrowser({ webgl: false });
let planner = null;
try {
  const page = await openViewer(browser, info.url);
  check(!(await page.evaluate(() => document.createElement('canvas').getContext('webgl2'))), 'this browser has no WebGL2');
  await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 60_000 });
  const mode = await page.evaluate(() => ({ renderer: window.ignav.mode.renderer, reason: window.ignav.mode.rendererReason, viewer: !!window.ignav.viewer }));
  check(mode.renderer === 'canvas' && /no WebGL/.test(mode.reason) && !mode.viewer, `navigation runs on the Canvas 2D views alone (${mode.reason})`);
  check(await page.evaluate(() => document.querySelector('#renderer option[value=webgl]').disabled), 'and the WebGL renderer cannot be chosen');
  check(await page.evaluate(() => document.querySelector('#tracker-view') === null && window.ignav.session.tracker_view === false),
        'the simulated optical tracker has no camera image to show');
  // Its working volume instead, with the tools in it (drawn from above and from the side).
  await page.waitForFunction(() => window.ignav.mode.trackerVolume.length >= 2, null, { timeout: 10_000 }).catch(() => {});
  const inVolume = await page.evaluate(() => ({ canvas: !!document.querySelector('#tracker-volume'), tools: window.ignav.mode.trackerVolume,
                                                volume: window.ignav.session.working_volume }));
  const names = inVolume.tools.map((t) => t.name);
  check(inVolume.canvas && inVolume.volume?.near_mm === 500 && names.includes('Stylus') && names.includes('Reference') && inVolume.tools.every((t) => t.inside),
        `the panel shows the tracker's working volume with ${names.join(', ')} inside it`);
  await page.locator('#tracker-volume').screenshot({ path: `${artifacts()}/nowebgl-tracker-volume.png` });

  const ctInfo = await page.evaluate(() => window.ignav.session.ct);
  const voxelOf = (p) => [0, 1, 2].map((i) => Math.round((p[i] - ctInfo.origin_lps_mm[i]) / ctInfo.spacing_mm[i]));
  const tiles = await page.evaluate(() => window.ignav.mode.tiles());
  check(['axial', 'coronal', 'sagittal', 'render'].every((k) => tiles.some((t) => t.kind === k)), 'it shows axial, coronal, sagittal and 3D views');
  const crop = (kind) => {
    const r = tiles.find((t) => t.kind === kind).rect;
    return page.screenshot({ clip: { x: r.left, y: r.top, width: r.width, height: r.height } });
  };
  const a = await page.evaluate(() => window.ignav.mode.shown);
  const expected = voxelOf(a.tip_lps_mm);
  check(a.slices.every((s, i) => Math.abs(s - expected[i]) <= 1), `the slices (${a.slices}) cross at the tip (voxel ${expected})`);
  const axialBefore = await crop('axial');
  await shot(page, 'nowebgl-first');

  // The simulated pointer moves on: the slices follow it.
  await page.waitForFunction(
    (p0) => {
      const s = window.ignav.mode.shown;
      return s.visible && s.tip_lps_mm && s.slices.every((v, i) => v !== p0[i]);
    },
    a.slices,
    { timeout: 60_000 },
  );
  const b = await page.evaluate(() => window.ignav.mode.shown);
  check(true, `every slice moved with the tip: ${a.slices} -> ${b.slices}`);
  check(!axialBefore.equals(await crop('axial')), 'and the axial view shows another picture');

  // The window: a preset changes what the slices show, and the numbers follow.
  await page.click('#sim-freeze'); // hold the slices still for the comparison
  await page.waitForFunction(() => !window.ignav.mode.shown.visible, null, { timeout: 10_000 });
  const plain = await crop('coronal');
  await page.getByRole('button', { name: 'Bone' }).click();
  await page.waitForTimeout(300);
  check(!plain.equals(await crop('coronal')), 'the bone window changes the coronal view');
  check((await page.inputValue('#window-min')) === '-500' && (await page.inputValue('#window-max')) === '1500', 'and shows -500 to 1500 HU');
  await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 10_000 });

  // Covered: the banner, and no pointer anywhere on the views.
  await page.click('#sim-occlude');
  await page.waitForFunction(() => !window.ignav.mode.shown.visible, null, { timeout: 10_000 });
  const covered = await pointerPixelsWhen(page, false);
  check((await page.locator('#banner').innerText()) === 'POINTER NOT SEEN' && covered.pixels === 0, `a covered pointer: "POINTER NOT SEEN", ${covered.pixels} pixels of the pointer's colour`);
  await shot(page, 'nowebgl-not-seen');
  await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 10_000 });
  const stats = await page.evaluate(() => window.ignav.mode.stats);
  console.log(`browser without WebGL (software compositing): ${stats.fps} fps, frame to screen p50 ${stats.latency_ms.p50.toFixed(0)} ms, ` +
              `p95 ${stats.latency_ms.p95.toFixed(0)} ms over ${stats.latency_ms.samples} frames`);

  // Planning needs WebGL: the page says so, and that navigation works without it.
  planner = await serve(['plan', ct, '--exit-after', '60', '--plan', join(artifacts(), 'nowebgl-plan.mrk.json')]);
  const plan = await browser.newPage();
  await plan.goto(planner.info.url);
  await plan.waitForFunction(() => window.ignav && (window.ignav.ready || window.ignav.error), null, { timeout: 60_000 });
  const error = await plan.evaluate(() => window.ignav.error ?? '');
  check(/planning needs WebGL2/.test(error) && /navigation works without it/.test(error), `the planner without WebGL: "${error}"`);
} catch (e) {
  failed(e);
} finally {
  planner?.child.kill('SIGINT');
  await finish(browser, child, 'no-WebGL e2e');
}
