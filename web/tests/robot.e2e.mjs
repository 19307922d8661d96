// SPDX-License-Identifier: BSD-3-Clause
// The needle robot's page end to end on the demo's simulated world: detect the beads (drawn in the
// views, the robot registered), check the demo's path and one beyond the robot's travel, align and
// watch the holder's pose change over the network until it rests on the path, then rescan and
// find the axis on the path. Bad bodies get 400s.
import { mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { check, failed, finish, openBrowser, openViewer, serve, shot } from './harness.mjs';

const dir = mkdtempSync(join(tmpdir(), 'ignav-robot-'));
const { child, info } = await serve(['robot', 'demo', '--folder', dir, '--speed', '20', '--exit-after', '240', '--max-view-voxels', '2000000']);
const browser = await openBrowser();
try {
  const page = await openViewer(browser, info.url);
  page.setDefaultTimeout(60_000);
  check(typeof info.robot === 'string' && /:\d+$/.test(info.robot), `the demo's robot serves on ${info.robot}`);
  const session = await page.evaluate(() => window.ignav.session);
  check(session.mode === 'robot' && session.plan.trajectories.length === 1, 'the page is the robot workflow, with the demo path planned');
  await page.waitForFunction(() => window.ignav.robot.polls > 2);

  const early = await page.evaluate(async () => {
    const r = await fetch('/api/robot/check', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(window.ignav.session.plan.trajectories[0]) });
    return { status: r.status, body: await r.json() };
  });
  check(early.status === 400 && /detect the holder first/.test(early.body.error), `a check before detection says what is missing: ${early.body.error}`);

  await page.click('#robot-detect');
  await page.waitForFunction(() => window.ignav.robot.detection !== null);
  const d = await page.evaluate(() => window.ignav.robot.detection);
  check(d.matched === 19 && d.rms_mm < 0.1, `19 of 19 beads matched (${d.matched}, RMS ${d.rms_mm.toFixed(3)} mm)`);
  const meshes = await page.evaluate(() => ['beads', 'holder', 'workspace'].filter((n) => window.ignav.viewer.meshes.get(n)?.visible !== false && window.ignav.viewer.meshes.has(n)));
  check(meshes.length === 3, `the beads, the holder and the working region are drawn (${meshes})`);

  await page.click('#robot-check');
  await page.waitForFunction(() => window.ignav.robot.check !== null);
  const c = await page.evaluate(() => window.ignav.robot.check);
  check(c.reachable && c.residual_offset_mm < 1e-6, `the demo path is reachable (joints ${c.joints_mm.map((q) => q.toFixed(2))})`);

  const far = await page.evaluate(async () => {
    const t = window.ignav.session.plan.trajectories[0];
    const shifted = { label: 'Far', entry_lps_mm: t.entry_lps_mm.map((v, i) => v + (i === 0 ? 60 : 0)), target_lps_mm: t.target_lps_mm.map((v, i) => v + (i === 0 ? 60 : 0)) };
    const r = await fetch('/api/robot/check', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(shifted) });
    return r.json();
  });
  check(!far.reachable && /beyond its 19 mm travel/.test(far.reason), `a path 60 mm aside is out of reach, and says which joint: ${far.reason}`);
  const bad = await page.evaluate(async () => {
    const r = await fetch('/api/robot/align', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ label: 'X', entry_lps_mm: [0, 0, 'a'], target_lps_mm: [0, 0, 0] }) });
    return { status: r.status, body: await r.json() };
  });
  check(bad.status === 400 && /entry_lps_mm/.test(bad.body.error), `a malformed path is refused: ${bad.body.error}`);

  const drawsBefore = await page.evaluate(() => window.ignav.robot.holderDraws);
  await page.click('#robot-align');
  await page.waitForFunction(() => window.ignav.robot.state?.phase === 'aligning' || window.ignav.robot.state?.phase === 'reached');
  await page.waitForFunction(() => window.ignav.robot.state?.phase === 'reached' || window.ignav.robot.state?.phase === 'failed', null, { timeout: 90_000 });
  const s = await page.evaluate(() => window.ignav.robot.state);
  const draws = await page.evaluate(() => window.ignav.robot.holderDraws);
  check(s.phase === 'reached', `the robot reached the path (${s.phase}: ${s.message})`);
  check(draws - drawsBefore >= 2, `the holder was redrawn as it moved (${draws - drawsBefore} times)`);
  check(s.achieved.target_offset_mm < 0.01, `through the registration its axis passes ${s.achieved.target_offset_mm.toFixed(4)} mm from the target`);
  await shot(page, 'robot-reached');

  await page.click('#robot-rescan');
  await page.waitForFunction(() => window.ignav.robot.rescan !== null, null, { timeout: 60_000 });
  const r = await page.evaluate(() => window.ignav.robot.rescan);
  check(r.matched === 19 && r.achieved.target_offset_mm < 0.25 && r.achieved.angle_deg < 0.3,
    `the rescan finds the axis ${r.achieved.target_offset_mm.toFixed(3)} mm and ${r.achieved.angle_deg.toFixed(3)} deg from the path`);
  await shot(page, 'robot-rescanned');
} catch (e) {
  failed(e);
} finally {
  await finish(browser, child, 'robot e2e');
}
