// SPDX-License-Identifier: BSD-3-Clause
// The planner end to end: open it on the real LEGO CT, place two fiducials and a trajectory by
// clicking on the slices, save, check the Slicer markups file, reload and find them again.
import { mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { check, env, failed, finish, near, openBrowser, openViewer, serve, shot } from './harness.mjs';

const dir = mkdtempSync(join(tmpdir(), 'ignav-plan-'));
const planPath = join(dir, 'plan.mrk.json');
// NiiVue draws on software WebGL here, and every click and wait runs on its frames: at 8 million
// voxels a click took 6-10 s to register (a quiet machine; the test took 62 s, 122 s in CI), at 2
// million 2 s (21 s in all). Nothing checked depends on the resolution. Waits and clicks allow 60 s.
const { child, info } = await serve(['plan', join(env('IGNAV_TEST_DATA_DIR'), 'lego_phantom_ct'), '--plan', planPath, '--exit-after', '240', '--max-view-voxels', '2000000']);
const browser = await openBrowser();
try {
  let page = await openViewer(browser, info.url);
  page.setDefaultTimeout(60_000);
  const tiles = await page.evaluate(() => window.ignav.viewer.tiles());
  check(['axial', 'coronal', 'sagittal', 'render'].every((k) => tiles.some((t) => t.kind === k)), 'the page shows axial, coronal, sagittal and 3D views');
  const axial = tiles.find((t) => t.kind === 'axial').rect;
  const at = (fx, fy) => [axial.left + fx * axial.width, axial.top + fy * axial.height];

  // Two fiducials, 80 px apart along the axial view's horizontal.
  const a = at(0.35, 0.4);
  const b = at(0.35 + 80 / axial.width, 0.4);
  await page.mouse.click(...a);
  await page.waitForFunction(() => window.ignav.mode.plan.fiducials.length === 1);
  await page.mouse.click(...b);
  await page.waitForFunction(() => window.ignav.mode.plan.fiducials.length === 2);
  const placed = await page.evaluate(() => window.ignav.mode.plan.fiducials);
  check(placed[0].label === 'F-1' && placed[1].label === 'F-2', `fiducials are labelled in order (${placed.map((f) => f.label)})`);
  // Both lie on the axial slice shown, 80 px apart at the view's scale (its field of view over its width).
  const mmPerPx = await page.evaluate(() => {
    const s = window.ignav.viewer.nv.screenSlices.find((t) => t.axCorSag === 0);
    const box = window.ignav.viewer.canvas.getBoundingClientRect();
    return s.fovMM[0] / (s.leftTopWidthHeight[2] * (box.width / window.ignav.viewer.canvas.width));
  });
  const d = Math.hypot(placed[0].p_lps_mm[0] - placed[1].p_lps_mm[0], placed[0].p_lps_mm[1] - placed[1].p_lps_mm[1]);
  check(Math.abs(placed[0].p_lps_mm[2] - placed[1].p_lps_mm[2]) < 1e-3, 'both fiducials lie on the axial slice that was clicked');
  check(Math.abs(d - 80 * mmPerPx) < 2 * mmPerPx, `the fiducials are ${d.toFixed(2)} mm apart, 80 px at ${mmPerPx.toFixed(3)} mm/px`);
  check(Math.abs(placed[1].p_lps_mm[1] - placed[0].p_lps_mm[1]) < 2 * mmPerPx, 'a horizontal step on the axial view keeps the anterior-posterior coordinate');

  // A trajectory: entry on the axial view, target on the coronal view.
  await page.check('#tool-trajectory');
  const coronal = tiles.find((t) => t.kind === 'coronal').rect;
  await page.mouse.click(...at(0.6, 0.3));
  await page.mouse.click(coronal.left + 0.5 * coronal.width, coronal.top + 0.6 * coronal.height);
  await page.waitForFunction(() => window.ignav.mode.plan.trajectories.length === 1);
  await shot(page, 'planner-placed');

  await page.click('#save');
  await page.waitForFunction(() => window.ignav.mode.saves === 1 && !window.ignav.mode.dirty);
  const saved = JSON.parse(readFileSync(planPath, 'utf8'));
  const lists = saved.markups;
  const fiducialList = lists.find((m) => m.name === 'Fiducials');
  check(saved['@schema']?.includes('markups-schema'), 'the file is a Slicer markups document');
  check(fiducialList?.coordinateSystem === 'LPS' && fiducialList.controlPoints.length === 2, 'the file holds the two fiducials, in LPS');
  check(
    fiducialList.controlPoints.every((p, i) => p.label === placed[i].label && near(p.position, placed[i].p_lps_mm, 1e-6)),
    'the saved positions and labels are the placed ones',
  );
  check(lists.some((m) => m.type === 'Line' && m.controlPoints.length === 2), 'the trajectory is saved as a Line markup');

  // Reload: the plan comes back from the file.
  await page.close();
  page = await openViewer(browser, info.url);
  page.setDefaultTimeout(60_000);
  const reloaded = await page.evaluate(() => window.ignav.mode.plan);
  check(reloaded.fiducials.length === 2 && reloaded.trajectories.length === 1, 'after a reload the page holds the two fiducials and the trajectory');
  check(reloaded.fiducials.every((f, i) => f.label === placed[i].label && near(f.p_lps_mm, placed[i].p_lps_mm, 1e-6)), 'at the same positions');
  const rows = await page.locator('#fiducial-table tr').count();
  check(rows === 2, `the fiducial table lists them (${rows} rows)`);
  await shot(page, 'planner-reloaded');

  // A plan the server must refuse says why.
  const refused = await page.evaluate(async () => {
    const r = await fetch('/api/plan', {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ fiducials: [{ label: 'F-1', p_lps_mm: [1, 'x', 3] }] }),
    });
    return { status: r.status, body: await r.json() };
  });
  check(refused.status === 400 && /F-1.*three finite numbers/.test(refused.body.error), `a bad plan is refused: ${refused.body.error}`);
  // A post that does not say it is JSON (what a form on another site sends) changes nothing.
  const untyped = await page.evaluate(async () => {
    const r = await fetch('/api/plan', { method: 'POST', body: JSON.stringify({ fiducials: [] }) });
    return { status: r.status, body: await r.json() };
  });
  check(untyped.status === 415 && /application\/json/.test(untyped.body.error), `a text/plain post is refused: ${untyped.status} ${untyped.body.error}`);
  const unchanged = JSON.parse(readFileSync(planPath, 'utf8')).markups.find((m) => m.name === 'Fiducials').controlPoints.length;
  check(unchanged === 2, 'and the saved plan is untouched');
} catch (e) {
  failed(e);
} finally {
  await finish(browser, child, 'planner e2e');
}
