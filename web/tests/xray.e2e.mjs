// SPDX-License-Identifier: BSD-3-Clause
// The X-ray registration's page end to end: a small simulated spine dataset (two vertebrae, three
// 128^2 views, the drill guide), `ignav register xray --view`; the page follows the search as it
// runs (the progress moves, the best overlays are fetched again), shows each view at the start and
// at the result, and draws the guide on the CT where the truth puts it. Bad overlay queries get 400s.
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { check, env, failed, finish, openBrowser, openViewer, serve, shot } from './harness.mjs';

const dir = mkdtempSync(join(tmpdir(), 'ignav-xray-'));
const sx = join(dir, 'sx');
execFileSync(env('IGNAV'), ['sim', 'spine-xray', '-q', '-o', sx, '--vertebrae', 'L3-L4', '--spacing-mm', '2', '--size', '128', '--pixel-mm', '2.4']);
const truth = JSON.parse(readFileSync(join(sx, 'truth.json'), 'utf8'));
const { child, info } = await serve(['register', 'xray', '--view', '--ct', join(sx, 'ct.nrrd'), '--geometry', join(sx, 'geometry.json'),
  '--search-mm', '10', '--search-deg', '5', '--component', join(sx, 'drill_guide.stl'), '--component-init', join(sx, 'T_carm_component_start.txt'), '-o', join(dir, 'out'), '--exit-after', '240']);
const browser = await openBrowser();
try {
  const page = await openViewer(browser, info.url);
  page.setDefaultTimeout(120_000);
  const session = await page.evaluate(() => window.ignav.session);
  check(session.mode === 'xray' && session.xray.views.map((v) => v.name).join() === 'AP,LAT,OBL40' && session.xray.component,
    `the page is the X-ray registration of three views with a component (${session.xray.views.map((v) => v.name)})`);

  await page.waitForFunction(() => ['done', 'failed'].includes(window.ignav.mode.state?.phase));
  const s = await page.evaluate(() => window.ignav.mode.state);
  const polls = await page.evaluate(() => window.ignav.mode.polls);
  check(s.phase === 'done', `the registration finished (${s.phase}${s.message ? `: ${s.message}` : ''}) in ${s.seconds.toFixed(1)} s, followed over ${polls} polls`);
  check(s.revision > 3 && s.search.level + 1 === s.search.levels, `the best pose moved ${s.revision} times, the last report from the finest level`);
  const seen = await page.evaluate(() => window.ignav.mode.phasesSeen);
  check(seen.includes('patient') && seen[seen.length - 1] === 'done', `the page saw the search run (phases ${seen.join(' -> ')})`);
  const stages = [...new Set(s.history.map((h) => h.stage))];
  const rows = await page.evaluate(() => document.getElementById('xray-history').rows.length);
  check(stages.join() === 'patient,component' && rows === s.history.length + 1, `every run is listed, the patient's then the component's (${s.history.length} runs)`);
  await page.waitForFunction(() => window.ignav.mode.guideDraws > 0 && [0, 1, 2].every((i) => document.getElementById(`xray-best-${i}`).complete));
  const images = await page.evaluate(() => [0, 1, 2].flatMap((i) => ['start', 'best'].map((at) => document.getElementById(`xray-${at}-${i}`)))
    .map((img) => ({ id: img.id, w: img.naturalWidth, h: img.naturalHeight, src: img.src })));
  check(images.every((m) => m.w === 128 && m.h === 128), `six overlays of 128 x 128 shown (${images.map((m) => `${m.id} ${m.w}x${m.h}`).join(', ')})`);
  check(images.filter((m) => m.id.includes('best')).every((m) => m.src.endsWith(`revision=${s.revision}`)), 'the best overlays are the last revision\'s');

  // Both overlays carry the model's edges, and in other places: the start is off, the result on the bone.
  const edges = await page.evaluate(async () => {
    const green = async (url) => {
      const bitmap = await createImageBitmap(await (await fetch(url)).blob());
      const c = new OffscreenCanvas(bitmap.width, bitmap.height);
      const g = c.getContext('2d');
      g.drawImage(bitmap, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data;
      const out = new Set();
      for (let i = 0; i < d.length; i += 4) if (d[i + 1] > 200 && d[i] < 30) out.add(i / 4);
      return out;
    };
    const [start, best] = [await green('/api/xray/overlay?view=0&at=start'), await green('/api/xray/overlay?view=0&at=best')];
    return { start: start.size, best: best.size, moved: [...best].filter((i) => !start.has(i)).length };
  });
  check(edges.start > 100 && edges.best > 100 && edges.moved > edges.best / 4,
    `the start's and the result's edges (${edges.start} and ${edges.best} pixels) differ in ${edges.moved} places`);

  // The guide's mesh in the CT where the truth puts it.
  const placed = await page.evaluate(async () => {
    const buffer = await (await fetch('/api/xray/component')).arrayBuffer();
    const [n] = new Uint32Array(buffer, 0, 1);
    const p = new Float32Array(buffer, 8, 3 * n);
    const c = [0, 0, 0];
    for (let i = 0; i < p.length; i++) c[i % 3] += p[i] / n;
    return { c, drawn: window.ignav.viewer.meshes.has('guide') };
  });
  const T = truth.T_ct_component;
  const off = Math.hypot(...[0, 1, 2].map((r) => placed.c[r] - T[4 * r + 3]));
  check(placed.drawn, 'the guide is drawn on the CT');
  const result = s.result;
  check(result && Math.abs(result.similarity.mean) > 0.3 && result.component, `the result: mean similarity ${result?.similarity.mean.toFixed(3)}, the component's GC ${result?.component?.similarity.mean.toFixed(3)}`);
  const found = s.T_ct_component;
  const tip = Math.hypot(...[3, 7, 11].map((k) => found[k] - T[k]));
  check(tip < 1.0, `the guide's origin in the CT ${tip.toFixed(2)} mm from the truth (the mesh's centre ${off.toFixed(1)} mm from that origin)`);
  await shot(page, 'xray-done');

  const bad = await page.evaluate(async () => Promise.all(['view=3', 'view=x', 'view=0&at=later'].map(async (q) => {
    const r = await fetch(`/api/xray/overlay?${q}`);
    return { q, status: r.status, error: (await r.json()).error };
  })));
  check(bad.every((b) => b.status === 400 && /from 0 to 2|expected start or best/.test(b.error)), `bad overlay queries are refused: ${bad.map((b) => `${b.q}: ${b.error}`).join('; ')}`);
} catch (e) {
  failed(e);
} finally {
  await finish(browser, child, 'xray e2e');
}
