// SPDX-License-Identifier: BSD-3-Clause
// The demo's navigation end to end (the real LEGO CT, the simulated tracker): nothing is shown
// until the scripted session has calibrated and registered; then every view follows the tip (the
// slices shown change as the pointer moves, on the state and on screenshots), and a covered
// pointer or a stalled tracker is shown as such, never at its last position.
import { artifacts, check, failed, finish, openBrowser, openViewer, pointerPixelsWhen, serve, shot } from './harness.mjs';

// The demo: the LEGO CT and its plan, the simulated webcam (calibrated first) watching printed
// markers, and the scripted session that pivot-calibrates the pointer and registers before the
// pointer is shown.
const { child, info } = await serve(['navigate', '--demo', '--igtl-port', '0', '--exit-after', '280', '--max-view-voxels', '8000000']);
const browser = await openBrowser();
try {
  const page = await openViewer(browser, info.url);
  const shown = () => page.evaluate(() => window.ignav.mode.shown);
  await page.waitForFunction(() => window.ignav.mode.connected && window.ignav.mode.state && window.ignav.mode.shown.banner !== 'NO CONNECTION TO IGNAV',
                             null, { timeout: 30_000 });
  const early = await shown();
  check(!early.visible && /CALIBRATION|REGISTRATION|NOT CALIBRATED|NO TRACKING|STALE/.test(early.banner), `before registration the pointer is not shown: "${early.banner}"`);
  await shot(page, 'navigate-before-registration');
  await page.waitForFunction(() => /\d+ poses, \d+° of rotation/.test(document.querySelector('#wf-pivot')?.textContent ?? ''), null, { timeout: 30_000 });
  check(true, `the panel shows the pivot's poses and rotation: "${await page.locator('#wf-pivot').innerText()}"`);
  await page.waitForFunction(() => /camera calibrated on \d+ views/.test(document.querySelector('#wf-demo')?.textContent ?? ''), null, { timeout: 10_000 });
  check(true, `and the webcam's calibration: "${await page.locator('#wf-demo').innerText()}"`);
  await page.waitForFunction(() => /held/.test(document.querySelector('#wf-registration')?.textContent ?? ''), null, { timeout: 30_000 });
  check(/touch F-\d+ and hold still/.test(await page.locator('#wf-registration').innerText()), 'then it asks for each fiducial in turn, with the hold\'s progress');
  try {
    await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 120_000 });
  } catch (e) {
    // Say where the scripted session stood (a missed touch, a refused registration, or slowness).
    const text = async (id) => (await page.locator(id).innerText().catch(() => '(none)')).replace(/\s+/g, ' ');
    console.log(`the pointer was not shown within 120 s; demo: "${await text('#wf-demo')}"; registration: "${await text('#wf-registration')}"; ` +
                `banner: "${(await shown()).banner}"`);
    console.log(`the session panel: "${await text('#workflow')}"`);
    throw e;
  }
  check(/tip .* RMS .* mm over \d+ poses/.test(await page.locator('#wf-pivot').innerText()), 'the session panel shows the pivot calibration with its RMS');
  // The panel follows the state within 0.1 s (it is redrawn at most 10 times a second).
  await page.waitForFunction(() => /true \(simulation\)/.test(document.querySelector('#workflow')?.textContent ?? ''), null, { timeout: 5_000 })
    .catch(() => {});
  const workflow = await page.locator('#workflow').innerText();
  if (!/true \(simulation\)/.test(workflow)) console.log(`the session panel reads: "${workflow.replace(/\s+/g, ' ')}"`);
  check(/FRE .* mm/.test(workflow) && /residual \d/.test(workflow) && /predicted TRE .* true \(simulation\)/.test(workflow) &&
          /small FRE does not mean a small TRE/.test(workflow),
        'and the registration with FRE, per-fiducial residuals, predicted and true TRE and the warning about FRE');
  await page.waitForFunction(() => /T-1: \d+\.\d+ mm off/.test(document.querySelector('#wf-accuracy')?.textContent ?? ''), null, { timeout: 30_000 });
  const accuracy = await page.locator('#wf-accuracy').innerText();
  const error = Number(/T-1: (\d+\.\d+) mm off/.exec(accuracy)[1]);
  check(error < 1.0, `the accuracy check at the first target: "${accuracy}"`);
  const ct = await page.evaluate(() => window.ignav.session.ct);
  const voxelOf = (p) => [0, 1, 2].map((i) => Math.round((p[i] - ct.origin_lps_mm[i]) / ct.spacing_mm[i]));
  // Headless Chromium's WebGL is SwiftShader (the CPU): the page draws with Canvas 2D by itself.
  const renderer = await page.evaluate(() => ({ renderer: window.ignav.mode.renderer, reason: window.ignav.mode.rendererReason }));
  check(renderer.renderer === 'canvas' && /SwiftShader/i.test(renderer.reason) && /NiiVue is not started/.test(renderer.reason) &&
          !(await page.evaluate(() => !!window.ignav.viewer)) && !(await page.locator('#gl').isVisible()),
        `software WebGL: the views are drawn with Canvas 2D, without NiiVue or its canvas (${renderer.reason})`);
  const tiles = await page.evaluate(() => window.ignav.mode.tiles());
  check(['axial', 'coronal', 'sagittal', 'render'].every((k) => tiles.some((t) => t.kind === k)), 'the page shows axial, coronal, sagittal and 3D views');
  const crops = async () => {
    const out = {};
    for (const t of tiles) out[t.kind] = await page.screenshot({ clip: { x: t.rect.left, y: t.rect.top, width: t.rect.width, height: t.rect.height } });
    return out;
  };

  // The slices cross at the tip: the voxel shown is the tip's (in the grid the page was served).
  // A loaded machine's camera can drop the pointer for a moment: wait for a picture that has it,
  // and check that very picture (read again later, it may have lost the tip once more).
  const shownWithTip = async (timeout) => {
    const handle = await page.waitForFunction(() => {
      const s = window.ignav.mode.shown;
      return Array.isArray(s?.tip_lps_mm) ? s : null;
    }, null, { timeout });
    return handle.jsonValue();
  };
  const a = await shownWithTip(10_000);
  const expected = voxelOf(a.tip_lps_mm);
  check(a.slices.every((s, i) => Math.abs(s - expected[i]) <= 1), `the slices (${a.slices}) cross at the tip (voxel ${expected})`);
  // The pointer's own colour on the views, read back from the canvas: drawn while current.
  const drawn = await pointerPixelsWhen(page, true);
  check(drawn.visible && drawn.pixels > 500, `the pointer is drawn on the views while current (${drawn.pixels} pixels of its colour; banner "${drawn.banner}")`);
  const before = await crops();
  await shot(page, 'navigate-first');

  // Wait until the pointer has gone to the other target (the tour dwells 3 s, moves 2 s).
  await page.waitForFunction(
    (p0) => {
      const s = window.ignav.mode.shown;
      return s.visible && s.tip_lps_mm && Math.hypot(...s.tip_lps_mm.map((v, i) => v - p0[i])) > 40;
    },
    a.tip_lps_mm,
    { timeout: 30_000 },
  );
  await page.waitForTimeout(500);
  const b = await shownWithTip(10_000);
  const after = await crops();
  await shot(page, 'navigate-moved');
  const names = ['sagittal (i)', 'coronal (j)', 'axial (k)'];
  for (let i = 0; i < 3; i++) check(b.slices[i] !== a.slices[i], `the ${names[i]} slice moved with the tip: ${a.slices[i]} -> ${b.slices[i]}`);
  for (const kind of ['axial', 'coronal', 'sagittal', 'render']) check(!before[kind].equals(after[kind]), `the ${kind} view shows another picture after the move`);

  // Covered markers: the pointer is shown as not seen, and is not drawn anywhere.
  await page.click('#sim-occlude');
  // A loaded machine's late frames may show as stale first; the covered pointer then shows as such.
  await page.waitForFunction(() => window.ignav.mode.shown.banner === 'POINTER NOT SEEN', null, { timeout: 10_000 }).catch(() => {});
  const hidden = await shown();
  const bannerText = await page.locator('#banner').innerText();
  check(hidden.banner === 'POINTER NOT SEEN' && (await page.locator('#banner').isVisible()), `a covered pointer shows "${bannerText}"`);
  check(hidden.tip_lps_mm === null, 'and no position is shown as current');
  await page.waitForTimeout(200); // a frame or two, drawn without it
  const covered = await pointerPixelsWhen(page, false);
  check(!covered.visible && covered.pixels === 0, `and the pointer is drawn nowhere (${covered.pixels} pixels of its colour)`);
  check((await page.locator('#readout').innerText()) === '—', 'the readout shows no distance');
  await shot(page, 'navigate-not-seen');
  await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 10_000 });
  check(true, 'the pointer comes back when uncovered');

  // A stalled tracker goes stale on the page's side: the server's clock decides.
  await page.click('#sim-freeze');
  await page.waitForFunction(() => window.ignav.mode.shown.banner.startsWith('TRACKING STALE'), null, { timeout: 10_000 });
  check(true, `a stalled tracker shows "${(await shown()).banner}"`);
  await shot(page, 'navigate-stale');
  await page.waitForFunction(() => window.ignav.mode.shown.visible, null, { timeout: 10_000 });

  // The camera's view beside the views: the simulated webcam's image with the markers outlined,
  // refreshed a few times a second.
  const loadsBefore = await page.evaluate(() => window.ignav.mode.trackerViewLoads);
  await page.waitForTimeout(2000);
  // The image is replaced a few times a second: read it between a load and the next request.
  await page
    .waitForFunction(() => { const i = document.querySelector('#tracker-view'); return i && i.complete && i.naturalWidth > 0; }, null, { timeout: 5_000 })
    .catch(() => {});
  const cameraView = await page.evaluate(() => {
    const img = document.querySelector('#tracker-view');
    return img && { width: img.naturalWidth, height: img.naturalHeight, shown: img.getBoundingClientRect().width, loads: window.ignav.mode.trackerViewLoads };
  });
  check(cameraView && cameraView.width === 320 && cameraView.height === 240 && cameraView.shown > 100,
        `the panel shows the camera's view (${cameraView?.width}x${cameraView?.height}, ${cameraView?.shown?.toFixed(0)} px wide)`);
  check(cameraView && cameraView.loads - loadsBefore >= 3, `refreshed a few times a second (${cameraView ? cameraView.loads - loadsBefore : 0} images in 2 s)`);
  await page.locator('#tracker-view').screenshot({ path: `${artifacts()}/navigate-camera-view.png` });

  // The plan's labels in the slices: none over another label or over another point's marker
  // (the demo plan's F-6/F-7 and F-1/F-2 lie close together, and Path-1's target beside F-2).
  const labels = await page.evaluate(() => window.ignav.mode.views.lastLabels);
  const overlap = (a, b) => a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom;
  for (const kind of ['axial', 'coronal', 'sagittal']) {
    const l = labels[kind];
    const clashes = [];
    for (let i = 0; i < (l?.placed.length ?? 0); i++)
      for (let j = i + 1; j < l.placed.length; j++) if (overlap(l.placed[i].box, l.placed[j].box)) clashes.push(`${l.placed[i].text}/${l.placed[j].text}`);
    check(l && l.placed.length > 0 && clashes.length === 0, `the ${kind} view's ${l?.placed.length} of ${l?.requested} plan labels print apart${clashes.length ? `: ${clashes.join(', ')}` : ''}`);
  }

  // The readout's numbers, against the geometry of the tip drawn and the plan: the distance to the
  // selected target, then along the trajectory (depth to go, distance off the line, angle).
  const plan = await page.evaluate(() => window.ignav.session.plan);
  const sub = (a, b) => a.map((v, i) => v - b[i]);
  const dotp = (a, b) => a.reduce((sum, v, i) => sum + v * b[i], 0);
  const len = (a) => Math.hypot(...a);
  const reading = () => page.evaluate(() => ({ tip: window.ignav.mode.shown.tip_lps_mm, text: document.querySelector('#readout').innerText,
                                                detail: document.querySelector('#readout-detail').innerText }));
  const target = plan.targets[0];
  await page.click(`#goto-${target.label}`);
  await page.waitForFunction((label) => document.querySelector('#readout').innerText.endsWith(`mm to ${label}`) && window.ignav.mode.shown.visible, target.label,
                             { timeout: 10_000 });
  const r1 = await reading();
  const said = Number(r1.text.split(' ')[0]);
  const distance = len(sub(target.p_lps_mm, r1.tip));
  check(r1.tip && Math.abs(said - distance) <= 0.051, `the readout "${r1.text}" is the tip's distance to ${target.label} (${distance.toFixed(2)} mm)`);
  check(/^move /.test(r1.detail), `with the direction to move: "${r1.detail}"`);
  const path = plan.trajectories[0];
  await page.click(`#goto-${path.label}`);
  await page.waitForFunction((label) => document.querySelector('#readout').innerText.endsWith(`along ${label}`) && window.ignav.mode.shown.visible, path.label,
                             { timeout: 10_000 });
  const r2 = await reading();
  const axis = sub(path.target_lps_mm, path.entry_lps_mm).map((v, _, a) => v / len(a));
  const toTarget = sub(path.target_lps_mm, r2.tip);
  const depth = dotp(toTarget, axis);
  const lateral = len(sub(toTarget, axis.map((v) => v * depth)));
  const numbers = r2.detail.match(/^([\d.]+) mm off the path .*, (\d+)° off its direction$/);
  check(r2.tip && Math.abs(Number(r2.text.split(' ')[0]) - depth) <= 0.051, `"${r2.text}": the depth to go along ${path.label} (${depth.toFixed(2)} mm)`);
  check(numbers && Math.abs(Number(numbers[1]) - lateral) <= 0.051, `"${r2.detail}": the tip's distance off the line (${lateral.toFixed(2)} mm)`);
  await page.click(`#goto-${target.label}`);

  const stats = await page.evaluate(() => window.ignav.mode.stats);
  console.log(`browser (software WebGL): ${stats.fps} fps, frame to screen p50 ${stats.latency_ms.p50.toFixed(0)} ms, p95 ${stats.latency_ms.p95.toFixed(0)} ms over ${stats.latency_ms.samples} frames`);
  check(stats.states > 100, `the page received the state stream (${stats.states} states)`);

  // NiiVue can still be had here: choosing WebGL loads the page again with ?renderer=webgl.
  check(!(await page.evaluate(() => document.querySelector('#renderer option[value=webgl]').disabled)), 'WebGL can still be chosen');
  await Promise.all([
    page.waitForURL(/[?&]renderer=webgl/, { timeout: 10_000 }),
    page.selectOption('#renderer', 'webgl'),
  ]);
  check(true, `and choosing it loads the page again, asking for NiiVue: ${page.url()} (web_workflow_e2e runs NiiVue so)`);

  // The server stops: the page says there is no connection, shows no pointer, and keeps trying.
  await page.waitForFunction(() => window.ignav?.ready && window.ignav.mode?.shown?.visible, null, { timeout: 90_000 });
  child.kill('SIGINT');
  await page.waitForFunction(() => window.ignav.mode.shown.banner === 'NO CONNECTION TO IGNAV', null, { timeout: 15_000 }).catch(() => {});
  const gone = await page.evaluate(() => ({ shown: window.ignav.mode.shown, status: document.querySelector('#status').innerText,
                                            banner: !document.querySelector('#banner').hidden }));
  check(gone.shown.banner === 'NO CONNECTION TO IGNAV' && gone.banner && !gone.shown.visible && gone.shown.tip_lps_mm === null,
        `with the server stopped the page shows "${gone.shown.banner}" and no pointer`);
  check(/connection lost; retrying/.test(gone.status), `and its status line says "${gone.status}"`);
  await shot(page, 'navigate-no-connection');
} catch (e) {
  failed(e);
} finally {
  await finish(browser, child, 'navigate e2e');
}
console.log(`artifacts: ${artifacts()}`);
