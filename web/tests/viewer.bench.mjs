// SPDX-License-Identifier: BSD-3-Clause
// The browser's side of navigation, measured: frames drawn per second and frame-to-screen latency
// (from the tracker's measurement to the display frame after it was drawn), with the simulated
// tracker at 120 Hz, for both renderers (Canvas 2D on the CPU, NiiVue's WebGL), with and without
// the 3D view, at full and half drawing resolution. Headless Chromium here has no GPU: WebGL is
// SwiftShader (the CPU). Three browsers: compositing the page through SwiftShader too (the flags
// the e2e tests use); compositing in software with WebGL still on SwiftShader; and no WebGL at
// all, as Chromium runs on a machine without a GPU once its SwiftShader fallback is gone (Canvas
// 2D only). `make bench` runs it; it prints a table.
// `smoke` after the seconds runs one browser, the halved volume and the Canvas 2D renderer only
// (scripts/bench.sh's CI run).
//   IGNAV=... IGNAV_WEB_DIR=... CHROMIUM=... IGNAV_TEST_DATA_DIR=... node tests/viewer.bench.mjs [seconds [smoke]]
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { env, openViewer, serve } from './harness.mjs';

const seconds = Number(process.argv[2] ?? 10);
const smoke = process.argv[3] === 'smoke';
const allBrowsers = [
  ['SwiftShader', ['--enable-unsafe-swiftshader', '--use-angle=swiftshader'], true],
  ['software', ['--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--disable-gpu-compositing'], true],
  ['no WebGL', ['--disable-gpu', '--disable-software-rasterizer'], false],
];
const browsers = smoke ? allBrowsers.slice(0, 1) : allBrowsers;
const allVolumes = [
  ['full CT (512x512x108)', '33554432', ['canvas', 'canvas half', 'webgl 3D', 'webgl', 'webgl half']],
  ['halved (256x256x108)', '8000000', ['canvas', 'webgl half']],
];
const volumes = smoke ? [[allVolumes[1][0], allVolumes[1][1], ['canvas']]] : allVolumes;
const settings = {
  canvas: { renderer: 'canvas', threeD: true, scale: '1', views: 'Canvas 2D: 3 planes + 3D' },
  'canvas half': { renderer: 'canvas', threeD: true, scale: '0.5', views: 'Canvas 2D: same, half res' },
  'webgl 3D': { renderer: 'webgl', threeD: true, scale: '1', views: 'WebGL: 3 planes + 3D (VR)' },
  webgl: { renderer: 'webgl', threeD: false, scale: '1', views: 'WebGL: 3 planes' },
  'webgl half': { renderer: 'webgl', threeD: false, scale: '0.5', views: 'WebGL: 3 planes, half res' },
};

// Sets a control the way a user does, without waiting on the page to be idle (software WebGL with
// volume rendering draws a frame in seconds).
const set = (page, id, value) =>
  page.evaluate(
    ([id, value]) => {
      const control = document.getElementById(id);
      if (control.type === 'checkbox') control.checked = value;
      else control.value = value;
      control.dispatchEvent(new Event('change'));
    },
    [id, value],
  );

const rows = [];
for (const [compositing, flags, webgl] of browsers) {
  const browser = await chromium.launch({ executablePath: env('CHROMIUM'), args: ['--no-sandbox', '--disable-background-networking', ...flags] });
  for (const [label, voxels, all] of volumes) {
    const configurations = all.filter((name) => webgl || settings[name].renderer === 'canvas');
    const { child, info } = await serve([
      'navigate', '--ct', join(env('IGNAV_TEST_DATA_DIR'), 'lego_phantom_ct'), '--tracker', 'sim', '--igtl-port', '-1',
      '--exit-after', String(configurations.length * (seconds + 30) + 120), '--max-view-voxels', voxels, '--quiet',
    ]);
    // Each renderer on a page opened for it: where WebGL is software the page starts NiiVue only
    // when its address asks for it.
    let page = null;
    let pageRenderer = '';
    for (const name of configurations) {
      const s = settings[name];
      if (pageRenderer !== s.renderer) {
        await page?.close();
        page = await openViewer(browser, `${info.url}?renderer=${s.renderer}`);
        pageRenderer = s.renderer;
        await page.setViewportSize({ width: 1280, height: 800 });
        await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 120_000 });
      }
      await set(page, 'show-3d', s.threeD);
      await set(page, 'drawing-scale', s.scale);
      await page.waitForTimeout(smoke ? 200 : 2000);
      const before = await page.evaluate(() => ({ draws: window.ignav.mode.stats.draws, t: performance.now() }));
      await page.evaluate(() => window.ignav.mode.resetStats());
      await page.waitForTimeout(seconds * 1000);
      const after = await page.evaluate(() => ({ draws: window.ignav.mode.stats.draws, t: performance.now(), lat: window.ignav.mode.stats.latency_ms }));
      const fps = ((after.draws - before.draws) * 1000) / (after.t - before.t);
      rows.push({ compositing, volume: label, views: s.views, fps, ...after.lat });
    }
    await page?.close();
    child.kill('SIGINT');
  }
  await browser.close();
}
console.log('\nviewer: headless Chromium at 1280x800, WebGL on SwiftShader; simulated tracker at 120 Hz, state at 60 Hz');
console.log('browser      volume                  views                           fps   frame-to-screen p50    p95    max (ms)');
for (const r of rows)
  console.log(`${r.compositing.padEnd(13)}${r.volume.padEnd(24)}${r.views.padEnd(30)}${r.fps.toFixed(1).padStart(5)}    ${r.p50.toFixed(0).padStart(8)} ${r.p95.toFixed(0).padStart(9)} ${r.max.toFixed(0).padStart(6)}`);
// A configuration that drew nothing, or measured no latency, is a broken page, not a slow one.
const broken = rows.filter((r) => !(r.fps > 0) || !Number.isFinite(r.p95));
if (broken.length > 0 || rows.length === 0) {
  console.error(`viewer bench: ${broken.length} of ${rows.length} configurations drew no frame or measured no latency`);
  process.exitCode = 1;
}
