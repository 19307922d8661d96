// SPDX-License-Identifier: BSD-3-Clause
// The page's guided workflows and displays on the simulated tracker (tip and registration known
// from the simulation, the pointer touring the plan): each workflow refuses what it cannot use and
// says why; the accuracy check measures the error at a target; the CT's isosurface follows its
// threshold; the 3D view shows the three planes through the tip.
import { fileURLToPath } from 'node:url';
import { join } from 'node:path';
import { check, env, failed, finish, openBrowser, openViewer, serve, shot } from './harness.mjs';

const plan = fileURLToPath(new URL('../../data/demo/lego_plan.mrk.json', import.meta.url));
const keyboard = fileURLToPath(new URL('../../data/demo/keyboard.json', import.meta.url));
const { child, info } = await serve(['navigate', '--ct', join(env('IGNAV_TEST_DATA_DIR'), 'lego_phantom_ct'), '--plan', plan, '--tracker', 'sim',
                                     '--keyboard', keyboard, '--igtl-port', '-1', '--exit-after', '240', '--max-view-voxels', '2000000']);
const browser = await openBrowser();
const text = (page, id) => page.locator(id).innerText();
const waitText = (page, id, pattern, timeout = 30_000) =>
  page.waitForFunction(([sel, source]) => new RegExp(source).test(document.querySelector(sel)?.textContent ?? ''), [id, pattern.source], { timeout })
    .catch(async (e) => {
      // Say what it read instead.
      console.log(`${id} never matched ${pattern}; it reads "${await page.locator(id).innerText().catch(() => '(nothing)')}"`);
      throw e;
    });
try {
  // NiiVue draws here (its meshes, its 3D view, its layouts are checked below); the Canvas 2D views
  // that software WebGL gets by default are the navigate test's.
  // On software WebGL NiiVue's first frames with the CT take seconds after the page is ready, and
  // the page runs no animation frame meanwhile: about 6 s for the 2 million voxels served here,
  // about 20 s for 8 million, on a quiet machine; a loaded one may need twice that. The volume is
  // small because every wait here runs on NiiVue's frames: the test took 153 s at 8 million, 95-98
  // s at 2 million.
  const page = await openViewer(browser, `${info.url}?renderer=webgl`);
  await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 120_000 });
  check(true, 'with the simulation\'s tip and registration the pointer is shown at once');

  // Asking for what does not fit: a clear reason, nothing breaks.
  await page.click('#wf-pivot-finish');
  await waitText(page, '#wf-error', /no pivot collection is running/);
  check(true, `"Compute" before collecting: "${await text(page, '#wf-error')}"`);

  // Pivoting refused: the touring pointer hardly turns.
  await page.click('#wf-pivot-start');
  await waitText(page, '#wf-pivot', /\d{2,} poses/);
  check(/pivot the pointer/.test(await text(page, '#wf-pivot')), `collecting: "${await text(page, '#wf-pivot')}"`);
  await page.waitForTimeout(1500);
  await page.click('#wf-pivot-finish');
  await waitText(page, '#wf-pivot', /refused/);
  const refusal = await text(page, '#wf-pivot');
  check(/degrees/.test(refusal), `a pivot with too little rotation is refused with the reason: "${refusal}"`);
  check(await page.evaluate(() => window.ignav.mode.shown.visible), 'and the tip already known stays in use');

  // Registration needs three touches at least. The touring pointer is covered meanwhile: its
  // rests at the tour's stops would otherwise be taken as touches, faster than NiiVue's software
  // volume rendering (a frame a second or two) lets this page show "touch F-1".
  await page.evaluate(() => window.ignav.mode.send({ command: 'sim.occlude', seconds: 20 }));
  await page.waitForFunction(() => window.ignav.mode.shown.banner === 'POINTER NOT SEEN', null, { timeout: 10_000 });
  await page.click('#wf-reg-start');
  await waitText(page, '#wf-registration', /touch F-1/);
  await page.click('#wf-reg-accept');
  await waitText(page, '#wf-error', /needs 3 or more/);
  check(true, `accepting with no touches: "${await text(page, '#wf-error')}"`);
  await page.click('#wf-cancel');
  await page.evaluate(() => window.ignav.mode.send({ command: 'sim.occlude', seconds: 0 }));
  await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 30_000 });

  // Surface registration: the tour's path is no tracing of the phantom: refused, with the reason.
  await waitText(page, '#wf-surface', /surface is ready/, 60_000);
  await page.click('#wf-surface-start');
  await waitText(page, '#wf-surface', /\d+ samples/);
  await page.waitForTimeout(2000);
  await page.click('#wf-surface-finish');
  await waitText(page, '#wf-surface', /refused/);
  check(/trace more/.test(await text(page, '#wf-surface')), `a poor tracing is refused: "${await text(page, '#wf-surface')}"`);

  // The accuracy check at a target the tour touches (the simulation's registration: tracker noise only).
  await page.selectOption('#wf-accuracy-point', 'T-2');
  await page.click('#wf-accuracy-start');
  await waitText(page, '#wf-accuracy', /T-2: \d+\.\d+ mm off/, 60_000);
  const accuracy = await text(page, '#wf-accuracy');
  check(Number(/(\d+\.\d+) mm off/.exec(accuracy)[1]) < 1.0, `the accuracy check: "${accuracy}"`);
  check(/T-2/.test(await text(page, '#accuracy-table')), 'and it is listed');

  // The three planes through the tip in the 3D view.
  const planes = await page.evaluate(() => window.ignav.viewer.nv.meshes.filter((m) => m.name.startsWith('plane-') && m.visible).map((m) => m.name));
  check(planes.length === 3, `the 3D view shows the planes through the tip (${planes})`);

  // The isosurface follows its threshold.
  const render = (await page.evaluate(() => window.ignav.viewer.tiles())).find((t) => t.kind === 'render').rect;
  const clip = { x: render.left, y: render.top, width: render.width, height: render.height };
  await page.click('#sim-occlude'); // hold the scene still: no pointer moving in the 3D view
  await page.waitForFunction(() => !window.ignav.mode.shown.visible, null, { timeout: 10_000 });
  const without = await page.screenshot({ clip });
  await page.check('#show-surface');
  await waitText(page, '#surface-info', /-300 HU: \d+ triangles/, 60_000);
  const plastic = Number(/(\d+) triangles/.exec(await text(page, '#surface-info'))[1]);
  await page.waitForTimeout(300);
  const withSurface = await page.screenshot({ clip });
  await shot(page, 'workflow-surface');
  check(!without.equals(withSurface), `the surface at -300 HU (${plastic} triangles) shows in the 3D view`);
  await page.fill('#surface-threshold', '500');
  await page.dispatchEvent('#surface-threshold', 'change');
  await waitText(page, '#surface-info', /^500 HU: \d+ triangles/, 60_000);
  const dense = Number(/(\d+) triangles/.exec(await text(page, '#surface-info'))[1]);
  check(dense !== plastic, `at 500 HU another surface (${dense} triangles)`);
  await page.fill('#surface-threshold', '5000');
  await page.dispatchEvent('#surface-threshold', 'change');
  await waitText(page, '#surface-info', /no surface: nothing in the volume crosses 5000/);
  check(true, `above the CT's values: "${await text(page, '#surface-info')}"`);
  await page.uncheck('#show-surface');

  // The virtual keyboard: the simulated pointer rests its tip on a key for 2 s, the key fires once.
  await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 10_000 });
  await page.click('#sim-touch-5'); // "Next view"
  await waitText(page, '#keyboard-state', /last: "Next view" → view\.next/);
  await page.waitForFunction(() => window.ignav.viewer.layout === 'render', null, { timeout: 10_000 });
  await shot(page, 'workflow-keyboard-view');
  check(true, `resting the tip on "Next view" changes the view to ${await page.evaluate(() => window.ignav.viewer.layout)}`);
  await page.waitForTimeout(2500);
  check((await page.evaluate(() => window.ignav.viewer.layout)) === 'render', 'one touch, one press (the view stays)');
  await page.click('#sim-touch-0'); // "Pivot"
  await waitText(page, '#wf-pivot', /pivot the pointer in a divot/);
  check(/last: "Pivot" → pivot\.start/.test(await text(page, '#keyboard-state')), 'resting the tip on "Pivot" starts the pivot calibration');
  await page.click('#wf-cancel');
} catch (e) {
  failed(e);
} finally {
  await finish(browser, child, 'workflow e2e');
}
