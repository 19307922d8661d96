// SPDX-License-Identifier: BSD-3-Clause
// The browser's side of navigation, measured: frames drawn per second and frame-to-screen latency
// (from the tracker's measurement to the display frame after it was drawn), with the simulated
// tracker at 120 Hz, for the CT as the page gets it by default and halved, with and without the 3D
// view. `make bench` runs it; it prints a table. Headless Chromium here draws with SwiftShader (the
// CPU), so these numbers are the floor a machine without a GPU gets.
//   IGNAV=... IGNAV_WEB_DIR=... CHROMIUM=... IGNAV_TEST_DATA_DIR=... node tests/viewer.bench.mjs [seconds]
import { join } from 'node:path';
import { env, openBrowser, openViewer, serve } from './harness.mjs';

const seconds = Number(process.argv[2] ?? 10);
const rows = [];
const browser = await openBrowser();
for (const [label, voxels] of [
  ['full CT (512x512x108)', '33554432'],
  ['halved in-plane (256x256x108)', '8000000'],
]) {
  const { child, info } = await serve([
    'navigate', '--ct', join(env('IGNAV_TEST_DATA_DIR'), 'lego_phantom_ct'), '--tracker', 'sim', '--igtl-port', '-1',
    '--exit-after', String(4 * seconds + 120), '--max-view-voxels', voxels, '--quiet',
  ]);
  for (const [width, height] of [[1280, 800]]) {
    const page = await openViewer(browser, info.url);
    await page.setViewportSize({ width, height });
    await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 60_000 });
    for (const [threeD, scale] of [[true, '1'], [false, '1'], [false, '0.5']]) {
      if (!threeD) await page.uncheck('#show-3d');
      await page.selectOption('#drawing-scale', scale);
      await page.waitForTimeout(1500);
      const before = await page.evaluate(() => ({ draws: window.ignav.mode.stats.draws, t: performance.now() }));
      await page.evaluate(() => window.ignav.mode.resetStats());
      await page.waitForTimeout(seconds * 1000);
      const after = await page.evaluate(() => ({ draws: window.ignav.mode.stats.draws, t: performance.now(), lat: window.ignav.mode.stats.latency_ms }));
      const fps = ((after.draws - before.draws) * 1000) / (after.t - before.t);
      rows.push({ volume: label, viewport: `${width}x${height}`, views: `${threeD ? '3 planes + 3D' : '3 planes'}${scale === '1' ? '' : ', half res'}`, fps, ...after.lat });
    }
    await page.close();
  }
  child.kill('SIGINT');
}
await browser.close();
console.log('\nviewer (headless Chromium, SwiftShader WebGL), simulated tracker at 120 Hz, state at 60 Hz');
console.log('volume                          viewport   views                     fps    frame-to-screen p50   p95   max (ms)');
for (const r of rows)
  console.log(`${r.volume.padEnd(32)}${r.viewport.padEnd(11)}${r.views.padEnd(26)}${r.fps.toFixed(1).padStart(5)}    ${r.p50.toFixed(0).padStart(8)} ${r.p95.toFixed(0).padStart(9)} ${r.max.toFixed(0).padStart(6)}`);
