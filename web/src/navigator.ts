// SPDX-License-Identifier: BSD-3-Clause
// The navigator: the server streams the pointer's state over a WebSocket; the three slices cross
// at its tip, the pointer is drawn in every view, and the selected target or trajectory gets its
// distance and direction. A pointer that cannot be shown as current is never drawn: the views say
// so, in red, over everything.
import type { NavState, ServerMessage, Session } from './protocol';
import { MeshBuilder, type Vec3, add, lpsToRas, scale } from './geometry';
import { type LabelRequest, placeLabels } from './labels';
import { PALETTE, type Rgba, css } from './palette';
import { drawPlan } from './planner';
import type { Voxels } from './nifti';
import { CanvasViews, softwareWebgl } from './slices';
import { surfaceControls } from './surface';
import { PlainWindow, type WindowTarget, el, fmtXyz, setStatus, windowControls } from './ui';
import type { ViewKind, Viewer } from './viewer';
import { workflowPanel } from './workflow';

interface KeyboardDescription {
  tool: string;
  hotspots: Array<{ name: string; action: string }>;
}

export interface NavigatorStats {
  states: number;
  draws: number;
  fps: number;
  latency_ms: { p50: number; p95: number; max: number; samples: number };
}

export type Renderer = 'webgl' | 'canvas';

export interface NavigatorMode {
  state: NavState | null;
  /** Who draws the views: NiiVue (WebGL) or the Canvas 2D views (the CPU). */
  renderer: Renderer;
  /** Why that renderer: the URL's choice, or what WebGL is here. */
  rendererReason: string;
  /** Each view's rectangle in client pixels, from whichever renderer draws. */
  tiles: () => Array<{ kind: ViewKind; rect: { left: number; top: number; width: number; height: number } }>;
  views: CanvasViews;
  shown: { visible: boolean; tip_lps_mm: Vec3 | null; slices: Vec3 | null; banner: string };
  selected: string;
  stats: NavigatorStats;
  connected: boolean;
  send: (command: object) => void;
  /** Starts the latency statistics afresh (a benchmark's measuring window). */
  resetStats: () => void;
  /** Camera images of the tracker view loaded so far (0 when the tracker is not a camera). */
  trackerViewLoads: number;
  /** The simulated tracker's view: the tools drawn in it last, and whether each is inside its volume. */
  trackerVolume: { name: string; inside: boolean }[];
}

const IN_PROGRESS: Record<string, string> = { pivot: 'PIVOT CALIBRATION', registration: 'REGISTRATION', surface: 'SURFACE REGISTRATION', accuracy: 'ACCURACY CHECK' };
const BANNERS: Record<string, string> = {
  unregistered: 'NOT CALIBRATED AND REGISTERED YET',
  pointer_not_seen: 'POINTER NOT SEEN',
  reference_not_seen: 'REFERENCE NOT SEEN',
  stale: 'TRACKING STALE',
  no_data: 'NO TRACKING DATA',
};

/** "3.1 mm L, 0.4 mm P, 12.0 mm S": which way to move, in the patient's words (LPS components). */
export function directionWords(v: Vec3): string {
  const axes: Array<[string, string]> = [
    ['L', 'R'],
    ['P', 'A'],
    ['S', 'I'],
  ];
  return v.map((c, i) => `${Math.abs(c).toFixed(1)} mm ${c >= 0 ? axes[i][0] : axes[i][1]}`).join(', ');
}

function pointerMesh(tip: Vec3, pointing: Vec3): MeshBuilder {
  const tipRas = lpsToRas(tip);
  const dir = lpsToRas(pointing); // a direction converts like a point here (a reflection of x and y)
  const coneBase = add(tipRas, scale(dir, -12));
  const handle = add(tipRas, scale(dir, -140));
  return new MeshBuilder().frustum(tipRas, coneBase, 0.2, 1.6).frustum(coneBase, handle, 1.6, 2.2);
}

/** The CT's bounding box in LPS (the corners of its voxel grid). */
function ctBounds(ct: Session['ct']): [Vec3, Vec3] {
  const lo: Vec3 = [Infinity, Infinity, Infinity];
  const hi: Vec3 = [-Infinity, -Infinity, -Infinity];
  for (let c = 0; c < 8; c++) {
    const ijk = [0, 1, 2].map((a) => ((c >> a) & 1 ? ct.dimensions[a] - 1 : 0) * ct.spacing_mm[a]);
    for (let r = 0; r < 3; r++) {
      const v = ct.origin_lps_mm[r] + ct.direction[3 * r] * ijk[0] + ct.direction[3 * r + 1] * ijk[1] + ct.direction[3 * r + 2] * ijk[2];
      lo[r] = Math.min(lo[r], v);
      hi[r] = Math.max(hi[r], v);
    }
  }
  return [lo, hi];
}

/** The three planes through the tip as frames over the CT's box, for the 3D view. */
const PLANES: Array<{ name: string; axis: number; rgba: Rgba }> = [
  { name: 'plane-sagittal', axis: 0, rgba: PALETTE.sagittal },
  { name: 'plane-coronal', axis: 1, rgba: PALETTE.coronal },
  { name: 'plane-axial', axis: 2, rgba: PALETTE.axial },
];
function planeFrame(tip: Vec3, axis: number, box: [Vec3, Vec3]): MeshBuilder {
  const [u, v] = [0, 1, 2].filter((a) => a !== axis);
  const corner = (cu: number, cv: number): Vec3 => {
    const p: Vec3 = [tip[0], tip[1], tip[2]];
    p[u] = box[cu][u];
    p[v] = box[cv][v];
    return lpsToRas(p);
  };
  const corners = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
  const m = new MeshBuilder();
  for (let i = 0; i < 4; i++) m.frustum(corners[i], corners[(i + 1) % 4], 0.6, 0.6, 4);
  return m;
}

function percentile(values: number[], q: number): number {
  if (values.length === 0) return 0;
  const sorted = [...values].sort((a, b) => a - b);
  return sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))];
}

/** The renderer the URL asks for (?renderer=webgl or canvas), else Canvas 2D where WebGL runs on
 * the CPU, else WebGL. */
function chooseRenderer(viewer: Viewer | null, noWebgl: string): { renderer: Renderer; reason: string } {
  if (!viewer) return { renderer: 'canvas', reason: noWebgl };
  const asked = new URLSearchParams(location.search).get('renderer');
  if (asked === 'webgl' || asked === 'canvas') return { renderer: asked, reason: 'as the page address asks' };
  const gl = softwareWebgl(viewer.nv.gl as WebGL2RenderingContext);
  return gl.software
    ? { renderer: 'canvas', reason: `WebGL here draws on the CPU (${gl.renderer})` }
    : { renderer: 'webgl', reason: `WebGL on ${gl.renderer}` };
}

/** Why the page runs without NiiVue, and whether choosing WebGL may reload it with NiiVue (where
 * WebGL is there but draws on the CPU). */
export interface WithoutViewer {
  noWebgl: string;
  webglOnReload: boolean;
}

/** The navigator on NiiVue's viewer, or (viewer null: a browser without WebGL, or one whose WebGL
 * is software) on the Canvas 2D views alone, from the voxels the page read itself. */
export function startNavigator(viewer: Viewer | null, session: Session, voxels: Voxels,
                               without: WithoutViewer = { noWebgl: '', webglOnReload: false }): NavigatorMode {
  const panel = document.getElementById('panel')!;
  const banner = document.getElementById('banner')!;
  document.getElementById('mode-title')!.textContent = `Navigating on ${session.ct.name}`;
  if (viewer) drawPlan(viewer, session.plan);
  const box = ctBounds(session.ct);
  const views = new CanvasViews(document.getElementById('views2d') as HTMLCanvasElement, session.ct, voxels.data, voxels, () => schedule());
  const chosen = chooseRenderer(viewer, without.noWebgl);
  const windowTarget: WindowTarget = viewer ?? new PlainWindow(session.ct.window, session.ct.range);

  const mode: NavigatorMode = {
    state: null,
    renderer: chosen.renderer,
    rendererReason: chosen.reason,
    tiles: () => (mode.renderer === 'canvas' || !viewer ? views.tiles() : viewer.tiles()),
    views,
    shown: { visible: false, tip_lps_mm: null, slices: null, banner: 'NO TRACKING DATA' },
    selected: session.plan.targets[0]?.label ?? session.plan.trajectories[0]?.label ?? '',
    stats: { states: 0, draws: 0, fps: 0, latency_ms: { p50: 0, p95: 0, max: 0, samples: 0 } },
    connected: false,
    send: () => {},
    resetStats: () => {},
    trackerViewLoads: 0,
    trackerVolume: [],
  };

  // The panel: what is tracked, the readout, the choice of target, the window, and for the
  // simulated tracker the faults a real one has.
  const readout = el('div', { className: 'readout', id: 'readout', textContent: '—' });
  const detail = el('div', { className: 'note', id: 'readout-detail' });
  const toolList = el('div', { className: 'note', id: 'tools' });
  const stats = el('div', { className: 'note', id: 'stats' });
  const choose = el('fieldset', {}, el('legend', { textContent: 'Guide to' }));
  const choice = (label: string, kind: string) => {
    const radio = el('input', { type: 'radio', name: 'target', value: label, checked: label === mode.selected, id: `goto-${label}` });
    radio.onchange = () => {
      mode.selected = label;
      schedule();
    };
    choose.append(el('label', {}, radio, ` ${label} (${kind})`));
  };
  session.plan.targets.forEach((t) => choice(t.label, 'target'));
  session.plan.trajectories.forEach((t) => choice(t.label, 'trajectory'));
  if (!mode.selected) choose.append(el('div', { className: 'note', textContent: 'The plan has no targets; plan some with ignav plan.' }));

  const workflow = workflowPanel(session.plan, (command) => mode.send(command));

  // What the camera sees (a camera tracker only): its image a few times a second, with the markers
  // found outlined and numbered and each tool's axes, so that a user can check the setup.
  const cameraView: HTMLElement[] = [];
  if (session.tracker_view === true) {
    const image = el('img', { id: 'tracker-view', alt: 'the camera image with the markers found', className: 'tracker-view' }) as HTMLImageElement;
    const refresh = () => {
      image.src = `/api/tracker-view.jpg?t=${Date.now()}`;
    };
    image.onload = () => {
      mode.trackerViewLoads++;
      setTimeout(refresh, 250);
    };
    image.onerror = () => setTimeout(refresh, 2000); // the server is gone for now; the connection status says so
    refresh();
    cameraView.push(el('h2', { textContent: 'Camera' }), image,
                    el('div', { className: 'note', textContent: 'Markers found are outlined with their ids, in their tool\'s colour (grey: no tool); each tracked tool shows its axes.' }));
  }
  // The simulated optical tracker's working volume (a cone along its z axis, from near to far) seen
  // from above and from the side, with every tool it tracks in it.
  const volume = session.working_volume as { near_mm: number; far_mm: number; half_angle_rad: number } | undefined;
  const volumeCanvas = volume ? (el('canvas', { id: 'tracker-volume', width: 300, height: 130, className: 'tracker-view' }) as HTMLCanvasElement) : null;
  if (volume && volumeCanvas) {
    cameraView.push(el('h2', { textContent: 'Tracker' }), volumeCanvas,
                    el('div', { className: 'note', textContent: `The tracker's working volume (${volume.near_mm}-${volume.far_mm} mm, ±${Math.round((volume.half_angle_rad * 180) / Math.PI)}°) from above and from the side; each tool where it is seen.` }));
  }
  const drawVolume = (s: NavState | null) => {
    if (!volume || !volumeCanvas) return;
    const g = volumeCanvas.getContext('2d')!;
    const W = volumeCanvas.width;
    const H = volumeCanvas.height;
    g.fillStyle = '#1d2127';
    g.fillRect(0, 0, W, H);
    const spread = volume.far_mm * Math.tan(volume.half_angle_rad);
    const panel = (left: number, title: string, across: 0 | 1) => {
      const w = W / 2 - 8;
      // depth (z) runs left to right, the other axis up and down; the tracker sits at the left.
      const sx = (w - 10) / volume.far_mm;
      const sy = (H - 24) / (2 * spread);
      const scale = Math.min(sx, sy);
      const x0 = left + 5;
      const y0 = H / 2 + 6;
      const at = (z: number, a: number): [number, number] => [x0 + z * scale, y0 + a * scale];
      const near = volume.near_mm * Math.tan(volume.half_angle_rad);
      g.strokeStyle = '#6d7a8c';
      g.fillStyle = 'rgba(109, 122, 140, 0.18)';
      g.beginPath();
      g.moveTo(...at(volume.near_mm, -near));
      g.lineTo(...at(volume.far_mm, -spread));
      g.lineTo(...at(volume.far_mm, spread));
      g.lineTo(...at(volume.near_mm, near));
      g.closePath();
      g.fill();
      g.stroke();
      g.fillStyle = '#c9d1dc';
      g.font = '10px system-ui, sans-serif';
      g.fillText(title, left + 5, 11);
      g.fillRect(x0 - 3, y0 - 3, 6, 6); // the tracker
      const drawn: { name: string; inside: boolean }[] = [];
      const labels: LabelRequest[] = [];
      for (const t of s?.tools ?? []) {
        const p = t.p_mm;
        if (!p) continue;
        const [x, y] = at(p[2], p[across]);
        const inside = p[2] >= volume.near_mm && p[2] <= volume.far_mm && Math.atan2(Math.hypot(p[0], p[1]), p[2]) <= volume.half_angle_rad;
        g.fillStyle = t.name === session.pointer ? css(PALETTE.pointer) : '#7fd0ff';
        g.beginPath();
        g.arc(x, y, 3, 0, 2 * Math.PI);
        g.fill();
        if (across === 0) labels.push({ text: t.name, x, y, radius: 3, priority: t.name === session.pointer ? 1 : 0 });
        drawn.push({ name: t.name, inside });
      }
      g.fillStyle = '#c9d1dc';
      for (const l of placeLabels(labels, (text) => g.measureText(text).width, 10, 2)) g.fillText(l.text, l.x, l.y);
      return drawn;
    };
    const above = panel(0, 'from above (x, z)', 0);
    panel(W / 2, 'from the side (y, z)', 1);
    mode.trackerVolume = above;
  };

  const sim = el('fieldset', {}, el('legend', { textContent: 'Simulated tracker' }));
  const keyboard = session.keyboard as KeyboardDescription | undefined;
  const keyboardInfo = el('div', { className: 'note', id: 'keyboard-state', textContent: 'no key touched' });
  const keyboardBox = el('fieldset', { id: 'keyboard' }, el('legend', { textContent: `Virtual keyboard (${keyboard?.tool ?? ''})` }),
                         el('div', { className: 'note', textContent: (keyboard?.hotspots ?? []).map((h) => h.name).join(' · ') }), keyboardInfo);
  let lastPress = 0;
  const updateKeyboard = (k: NavState['keyboard']) => {
    if (!k) return;
    const touching = k.touching ? `touching "${k.touching}" (${Math.round(100 * k.progress)} %)` : 'no key touched';
    const last = k.last ? ` · last: "${k.last.name}" → ${k.last.action}${k.last.result === 'ok' ? '' : `: ${k.last.result}`}` : '';
    keyboardInfo.textContent = touching + last;
    if (k.last && k.last.seq !== lastPress) {
      lastPress = k.last.seq;
      if (k.last.action === 'view.next') {
        viewer?.nextLayout();
        views.nextLayout();
      }
    }
  };
  if (session.simulated) {
    (keyboard?.hotspots ?? []).forEach((h, i) =>
      sim.append(el('button', { id: `sim-touch-${i}`, textContent: `Touch "${h.name}"`, onclick: () => mode.send({ command: 'sim.touch', hotspot: h.name, seconds: 2 }) }), ' '),
    );
    sim.append(
      el('button', { id: 'sim-occlude', textContent: 'Cover the pointer 3 s', onclick: () => mode.send({ command: 'sim.occlude', seconds: 3 }) }),
      ' ',
      el('button', { id: 'sim-freeze', textContent: 'Stall the tracker 2 s', onclick: () => mode.send({ command: 'sim.freeze', seconds: 2 }) }),
    );
  }
  // The 3D view costs the most to draw; a machine without a GPU keeps up better without it.
  const show3d = el('input', { type: 'checkbox', checked: true, id: 'show-3d' });
  show3d.onchange = () => {
    views.show3d = show3d.checked;
    viewer?.show3d(show3d.checked);
    schedule();
  };
  const scale = el('select', { id: 'drawing-scale' }, el('option', { value: '1', textContent: 'full' }), el('option', { value: '0.5', textContent: 'half' }));
  scale.onchange = () => {
    views.drawingScale = Number(scale.value);
    viewer?.setDrawingScale(Number(scale.value));
    schedule();
  };
  // Who draws: NiiVue's WebGL (volume rendering, the CT's surface) or Canvas 2D on the CPU (the
  // slices, the planes in 3D, the plan and the pointer; fast where WebGL is software).
  const rendererChoice = el('select', { id: 'renderer' }, el('option', { value: 'webgl', textContent: 'WebGL (NiiVue)' }),
                            el('option', { value: 'canvas', textContent: 'Canvas 2D (CPU)' }));
  const rendererNote = el('div', { className: 'note', id: 'renderer-note' });
  if (!viewer && !without.webglOnReload) (rendererChoice.options[0] as HTMLOptionElement).disabled = true;
  const useRenderer = (asked: Renderer, reason: string) => {
    if (asked === 'webgl' && !viewer && without.webglOnReload) {
      const url = new URL(location.href);
      url.searchParams.set('renderer', 'webgl');
      location.assign(url.toString());  // the page again, with NiiVue started
      return;
    }
    const renderer = viewer ? asked : 'canvas';
    mode.renderer = renderer;
    mode.rendererReason = reason;
    rendererChoice.value = renderer;
    const onCanvas = renderer === 'canvas';
    // Out of the page, not merely hidden: software compositing then skips its layer.
    views.canvas.style.display = onCanvas ? 'block' : 'none';
    if (viewer) {
      viewer.canvas.style.display = onCanvas ? 'none' : 'block';
      viewer.deferWindow = onCanvas;
      if (!onCanvas) {
        viewer.nv.resizeListener();
        viewer.applyPendingWindow();
      }
    }
    rendererNote.textContent = `${reason}.` + (onCanvas ? ' Volume rendering and the CT surface show with WebGL only.' : '') +
      (without.webglOnReload ? ' Choosing WebGL reloads the page with NiiVue, which is slow here.' : '');
    schedule();
  };
  rendererChoice.onchange = () => useRenderer(rendererChoice.value as Renderer, 'as chosen here');
  views.onWindowDrag = (dx, dy) => {
    const w = windowTarget.window();
    const width = Math.max(1, (w.max - w.min) * Math.exp(dx * 0.005));
    const level = (w.max + w.min) / 2 - dy * 0.005 * width;
    windowTarget.setWindow(level - width / 2, level + width / 2);
    windowTarget.onWindowChange?.();
    schedule();
  };
  panel.replaceChildren(
    el('h2', { textContent: 'Tip' }),
    readout,
    detail,
    ...cameraView,
    choose,
    workflow.element,
    ...(keyboard ? [keyboardBox] : []),
    windowControls(windowTarget, () => schedule()),
    viewer ? surfaceControls(viewer) : el('div', { className: 'note', textContent: 'The CT surface and volume rendering need WebGL.' }),
    el('label', {}, show3d, ' 3D view'),
    el('label', {}, 'Drawing resolution ', scale),
    el('label', {}, 'Views drawn by ', rendererChoice),
    rendererNote,
    ...(session.simulated ? [sim] : []),
    el('h2', { textContent: 'Tracking' }),
    el('div', { className: 'note', textContent: `${session.tracker}` }),
    el('div', { className: 'note', textContent: `Registration: ${session.registration}` }),
    el('div', { className: 'note', textContent: `Tip offset ${fmtXyz(session.p_pointer_tip_mm as Vec3)} mm; stale after ${session.validity_ms} ms` }),
    el('div', {
      className: 'note',
      textContent: session.igtl_port ? `OpenIGTLink on port ${session.igtl_port}` : 'OpenIGTLink off',
    }),
    toolList,
    stats,
  );

  // Drawing: the newest state wins; one draw per display frame at most.
  let scheduled = false;
  const latencies: number[] = [];
  const drawTimes: number[] = [];
  mode.resetStats = () => {
    latencies.length = 0;
  };
  const schedule = () => {
    if (scheduled) return;
    scheduled = true;
    requestAnimationFrame(apply);
  };

  /** What the banner says when the pointer cannot be shown as current. */
  const bannerText = (s: NavState | null): string => {
    if (!mode.connected) return 'NO CONNECTION TO IGNAV';
    if (s?.tracker_error) return `TRACKER STOPPED: ${s.tracker_error}`;
    if (s?.session?.phase === 'failed') return 'SESSION STOPPED: SEE THE PANEL';
    const active = s?.workflow?.active;
    if (s?.visibility === 'unregistered' && active && active !== 'none') return `${IN_PROGRESS[active]} IN PROGRESS`;
    const text = BANNERS[s?.visibility ?? 'no_data'] ?? 'NOT TRACKED';
    return s?.visibility === 'stale' ? `${text} (${(s.age_ms / 1000).toFixed(1)} s old)` : text;
  };

  const apply = () => {
    scheduled = false;
    const now = performance.now();
    const s = mode.state;
    const ok = mode.connected && s !== null && s.visibility === 'ok' && s.tip_lps_mm !== undefined && s.pointing_lps !== undefined;
    const text = ok ? '' : bannerText(s);
    banner.textContent = text;
    banner.hidden = ok;
    if (mode.renderer === 'canvas' || !viewer) {
      const slices = views.draw({
        tip: ok ? s!.tip_lps_mm! : null,
        pointing: ok ? s!.pointing_lps! : null,
        plan: session.plan,
        selected: mode.selected,
        window: windowTarget.window(),
      });
      mode.shown = { visible: ok, tip_lps_mm: ok ? s!.tip_lps_mm! : null, slices, banner: text };
    } else if (ok) {
      viewer.setCrosshairLps(s.tip_lps_mm!, false);
      viewer.nv.setCrosshairWidth(1);
      viewer.nv.opts.show3Dcrosshair = true;
      viewer.setMesh('pointer', pointerMesh(s.tip_lps_mm!, s.pointing_lps!), PALETTE.pointer, false);
      for (const p of PLANES) viewer.setMesh(p.name, planeFrame(s.tip_lps_mm!, p.axis, box), p.rgba, false);
      mode.shown = { visible: true, tip_lps_mm: s.tip_lps_mm!, slices: viewer.sliceVoxels(), banner: '' };
    } else {
      // Never the last position as if current: no pointer, no crosshair, a red banner.
      viewer.setMesh('pointer', new MeshBuilder(), [0, 0, 0, 0], false);
      for (const p of PLANES) viewer.setMesh(p.name, new MeshBuilder(), [0, 0, 0, 0], false);
      viewer.nv.setCrosshairWidth(0);
      viewer.nv.opts.show3Dcrosshair = false;
      mode.shown = { visible: false, tip_lps_mm: null, slices: viewer.sliceVoxels(), banner: text };
    }
    if (viewer && mode.renderer === 'webgl') viewer.nv.drawScene();
    mode.stats.draws++;
    drawTimes.push(now);
    while (drawTimes.length > 0 && now - drawTimes[0] > 1000) drawTimes.shift();
    mode.stats.fps = drawTimes.length;
    updateReadout(s, ok);
    workflow.update(s?.workflow, s?.session);
    updateKeyboard(s?.keyboard);
    // Frame to screen: from the tracker's measurement (wall clock, same machine) to the next
    // display frame after the draw, when what was drawn is on screen.
    const measured = ok ? s!.frame_wall_ms : undefined;
    if (measured !== undefined) {
      requestAnimationFrame(() => {
        latencies.push(Date.now() - measured); // the wall clock, as the server stamps it
        if (latencies.length > 600) latencies.shift();
        mode.stats.latency_ms = {
          p50: percentile(latencies, 0.5),
          p95: percentile(latencies, 0.95),
          max: Math.max(...latencies),
          samples: latencies.length,
        };
      });
    }
  };

  const updateReadout = (s: NavState | null, ok: boolean) => {
    readout.classList.toggle('stale', !ok);
    if (!ok || !s) {
      readout.textContent = '—';
      detail.textContent = banner.textContent ?? '';
    } else {
      const target = s.targets?.find((t) => t.label === mode.selected);
      const path = s.trajectories?.find((t) => t.label === mode.selected);
      if (target) {
        readout.textContent = `${target.distance_mm.toFixed(1)} mm to ${target.label}`;
        detail.textContent = `move ${directionWords(target.tip_to_target_lps)}`;
      } else if (path) {
        readout.textContent = `${path.depth_mm.toFixed(1)} mm to go along ${path.label}`;
        detail.textContent = `${path.lateral_mm.toFixed(1)} mm off the path (${directionWords(path.tip_to_line_lps)}), ${path.angle_deg.toFixed(0)}° off its direction`;
      } else {
        readout.textContent = `tip at ${fmtXyz(s.tip_lps_mm!)}`;
        detail.textContent = 'LPS mm';
      }
    }
    toolList.textContent = (s?.tools ?? []).map((t) => `${t.name}: ${t.status}`).join(' · ');
    drawVolume(s);
    const st = mode.stats;
    stats.textContent = `${st.fps} fps · frame to screen ${st.latency_ms.p50.toFixed(0)} ms (p95 ${st.latency_ms.p95.toFixed(0)}) · ${st.states} states`;
  };

  // The connection, kept up: a server restart or a dropped link shows as such, then reconnects.
  const connect = () => {
    const ws = new WebSocket(`ws://${location.host}/ws`);
    ws.onopen = () => {
      mode.connected = true;
      mode.send = (command) => ws.readyState === WebSocket.OPEN && ws.send(JSON.stringify(command));
      setStatus('connected');
    };
    ws.onmessage = (event) => {
      const message = JSON.parse(event.data as string) as ServerMessage;
      if (message.type === 'error') workflow.showError(message.action ? `${message.action}: ${message.text}` : message.text);
      if (message.type !== 'state') return;
      mode.state = message;
      mode.stats.states++;
      schedule();
    };
    ws.onclose = () => {
      mode.connected = false;
      mode.send = () => {};
      setStatus('connection lost; retrying', true);
      schedule();
      setTimeout(connect, 1000);
    };
  };
  connect();
  useRenderer(chosen.renderer, chosen.reason);
  return mode;
}
