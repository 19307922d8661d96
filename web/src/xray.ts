// SPDX-License-Identifier: BSD-3-Clause
// The X-ray registration's page (`ignav register xray --view`): each radiograph twice, with the
// model's edges (green) at the start and at the best pose so far, the search's progress as it
// runs (the stage, the pyramid level, the CMA-ES run, the best similarity, every run's so far;
// the server starts the registration when this page first asks for its state), and the known
// component's mesh drawn on the CT where the best poses put it. The state is polled from the
// server a few times a second; the overlays and the mesh are fetched again when its revision moves.
import { getJson } from './api';
import { type Vec3, rasToLps } from './geometry';
import { PALETTE } from './palette';
import type { Session, XrayPageState, XraySession } from './protocol';
import { parseSurface, surfaceControls } from './surface';
import { el, setStatus, windowControls } from './ui';
import type { Viewer } from './viewer';

export interface XrayPanel {
  state: XrayPageState | null;
  polls: number;
  /** Overlays loaded (each view's start once, its best at each revision). */
  overlaysLoaded: number;
  /** Times the component's mesh was drawn. */
  guideDraws: number;
  /** The phases the polls saw, in order, each once. */
  phasesSeen: string[];
}

const STAGE = { loaded: 'waiting', patient: 'the patient (CT)', component: 'the known component', done: 'done', failed: 'failed' } as const;

export function startXrayPanel(viewer: Viewer, session: Session): XrayPanel {
  const panel: XrayPanel = { state: null, polls: 0, overlaysLoaded: 0, guideDraws: 0, phasesSeen: [] };
  const xray = session.xray as XraySession;
  const phase = el('div', { id: 'xray-phase' });
  const bar = el('progress', { id: 'xray-progress', max: 1, value: 0 });
  const detail = el('div', { id: 'xray-detail', className: 'note' });
  const outcome = el('div', { id: 'xray-result', className: 'note' });
  const history = el('table', { id: 'xray-history', className: 'note' });
  const image = (view: number, at: 'start' | 'best') => {
    const img = el('img', { id: `xray-${at}-${view}`, alt: `${xray.views[view].name} at the ${at}`, title: 'open full size' });
    img.style.width = '140px';
    img.style.cursor = 'zoom-in';
    img.onload = () => panel.overlaysLoaded++;
    img.onerror = () => setStatus(`the ${at} overlay of ${xray.views[view].name} did not load`, true);
    img.onclick = () => window.open(img.src, '_blank');
    return img;
  };
  const starts = xray.views.map((_, i) => image(i, 'start'));
  const bests = xray.views.map((_, i) => image(i, 'best'));
  starts.forEach((img, i) => (img.src = `/api/xray/overlay?view=${i}&at=start`));
  const rows = xray.views.map((v, i) =>
    el('div', {}, el('div', { className: 'note', textContent: `${v.name} (${v.columns} x ${v.rows})` }), starts[i], ' ', bests[i]),
  );

  let revision = -1;
  const poll = async () => {
    let s: XrayPageState;
    try {
      s = await getJson<XrayPageState>('/api/xray/state');
    } catch (e) {
      detail.textContent = `the server did not answer (${(e as Error).message})`;
      setTimeout(poll, 1000);
      return;
    }
    panel.state = s;
    panel.polls++;
    if (panel.phasesSeen[panel.phasesSeen.length - 1] !== s.phase) panel.phasesSeen.push(s.phase);
    if (history.rows.length !== s.history.length + 1)
      history.replaceChildren(
        el('tr', {}, ...['stage', 'level', 'run', 'similarity'].map((h) => el('th', { textContent: h }))),
        ...s.history.map((h) =>
          el('tr', {}, ...[h.stage, `1/${h.factor}`, `${h.run + 1}/${h.runs}`, h.similarity.toFixed(4)].map((t) => el('td', { textContent: t }))),
        ),
      );
    phase.textContent = `Registering: ${STAGE[s.phase]}${s.message ? `: ${s.message}` : ''} (${s.seconds.toFixed(1)} s)`;
    phase.style.color = s.phase === 'failed' ? 'var(--warn)' : '';
    if (s.search) {
      const k = s.search;
      // Progress within a stage: its levels, each level's runs (the global stage restarts).
      bar.value = (k.level + (k.run + 1) / k.runs) / k.levels;
      detail.textContent = `level ${k.level + 1} of ${k.levels} (1/${k.factor} resolution), run ${k.run + 1} of ${k.runs}: best similarity ${k.similarity.toFixed(4)} after ${k.evaluations} DRR sets`;
    }
    if (s.revision !== revision) {
      revision = s.revision;
      bests.forEach((img, i) => (img.src = `/api/xray/overlay?view=${i}&at=best&revision=${s.revision}`));
      if (xray.component && s.T_carm_component) await drawGuide();
    }
    if (s.phase === 'done' && s.result) {
      const r = s.result;
      outcome.textContent =
        `the patient: mean similarity ${r.similarity.mean.toFixed(4)}, ${r.evaluations} DRR sets` +
        (r.component ? `; the component: mean GC ${r.component.similarity.mean.toFixed(4)} in ${r.component.seconds.toFixed(1)} s` : '') +
        `; ${r.seconds.toFixed(1)} s in all`;
      setStatus('registered: the overlays show the result');
      bar.value = 1;
      return;
    }
    if (s.phase === 'failed') {
      setStatus(`the registration failed: ${s.message}`, true);
      return;
    }
    setTimeout(poll, 300);
  };
  const drawGuide = async () => {
    try {
      const response = await fetch('/api/xray/component', { cache: 'no-store' });
      if (!response.ok) return; // 404 until the component has a pose
      const mesh = parseSurface(await response.arrayBuffer());
      viewer.setMeshArrays('guide', mesh.pts, mesh.tris, PALETTE.guide);
      panel.guideDraws++;
      if (panel.guideDraws === 1) {
        // The slices through the component's centre the first time it shows.
        const c: Vec3 = [0, 0, 0];
        for (let i = 0; i < mesh.pts.length; i++) c[i % 3] += (3 * mesh.pts[i]) / mesh.pts.length;
        viewer.setCrosshairLps(rasToLps(c));
      }
    } catch (e) {
      setStatus(`the component's mesh: ${(e as Error).message}`, true);
    }
  };

  document.getElementById('mode-title')!.textContent = `X-ray registration on ${session.ct.name}`;
  viewer.show3d(true);
  document.getElementById('panel')!.append(
    el(
      'fieldset',
      { id: 'xray-panel' },
      el('legend', { textContent: 'X-ray registration' }),
      phase,
      bar,
      detail,
      history,
      outcome,
      el('div', { className: 'note', textContent: 'Per view: the start (left) and the best pose so far (right), the model\'s edges in green; click one for full size.' }),
      ...rows,
    ),
    windowControls(viewer),
    surfaceControls(viewer),
  );
  void poll();
  return panel;
}
