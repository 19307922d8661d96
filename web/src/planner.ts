// SPDX-License-Identifier: BSD-3-Clause
// The planner: click on a slice to place registration fiducials, targets, or a trajectory (entry,
// then target); rename or delete them; save them to the server, which writes Slicer markups.
import { postJson } from './api';
import type { Plan, Session } from './protocol';
import { MeshBuilder, lpsToRas, type Vec3 } from './geometry';
import { PALETTE } from './palette';
import { surfaceControls } from './surface';
import { el, fmtXyz, setStatus, windowControls } from './ui';
import type { Viewer } from './viewer';

type Tool = 'look' | 'fiducial' | 'target' | 'trajectory';

export interface PlannerState {
  plan: Plan;
  tool: Tool;
  pendingEntry: Vec3 | null;
  dirty: boolean;
  saves: number;
}

function nextLabel(prefix: string, taken: Array<{ label: string }>): string {
  for (let n = taken.length + 1; ; n++) {
    const label = `${prefix}-${n}`;
    if (!taken.some((t) => t.label === label)) return label;
  }
}

export function drawPlan(viewer: Viewer, plan: Plan, pendingEntry: Vec3 | null = null): void {
  const fiducials = new MeshBuilder();
  for (const f of plan.fiducials) fiducials.sphere(lpsToRas(f.p_lps_mm), 1.5);
  viewer.setMesh('fiducials', fiducials, PALETTE.fiducial);
  const targets = new MeshBuilder();
  for (const t of plan.targets) targets.sphere(lpsToRas(t.p_lps_mm), 2.0);
  viewer.setMesh('targets', targets, PALETTE.target);
  const paths = new MeshBuilder();
  for (const t of plan.trajectories) {
    paths.frustum(lpsToRas(t.entry_lps_mm), lpsToRas(t.target_lps_mm), 0.6, 0.6);
    paths.sphere(lpsToRas(t.target_lps_mm), 1.6);
  }
  if (pendingEntry) paths.sphere(lpsToRas(pendingEntry), 1.2);
  viewer.setMesh('trajectories', paths, PALETTE.trajectory);
}

export function startPlanner(viewer: Viewer, session: Session): PlannerState {
  const state: PlannerState = { plan: session.plan, tool: 'fiducial', pendingEntry: null, dirty: false, saves: 0 };
  const panel = document.getElementById('panel')!;
  document.getElementById('mode-title')!.textContent = `Planning on ${session.ct.name}`;

  const toolBox = el('fieldset', {}, el('legend', { textContent: 'Click on a slice to place' }));
  const tools: Array<[Tool, string]> = [
    ['fiducial', 'Registration fiducial'],
    ['target', 'Target'],
    ['trajectory', 'Trajectory: entry, then target'],
    ['look', 'Nothing (move the slices)'],
  ];
  for (const [tool, text] of tools) {
    const radio = el('input', { type: 'radio', name: 'tool', value: tool, checked: tool === state.tool, id: `tool-${tool}` });
    radio.onchange = () => {
      state.tool = tool;
      state.pendingEntry = null;
      drawPlan(viewer, state.plan);
    };
    toolBox.append(el('label', {}, radio, ' ', text));
  }

  const lists = el('div');
  const saveButton = el('button', { className: 'primary', textContent: 'Save plan', id: 'save' });
  const saveNote = el('div', { className: 'note', id: 'save-note', textContent: `Saves to ${session.plan_path}` });

  const changed = () => {
    state.dirty = true;
    drawPlan(viewer, state.plan, state.pendingEntry);
    render();
    setStatus('unsaved changes');
  };

  const row = (label: string, xyz: string, onRename: (s: string) => boolean, onDelete: () => void, kind: string) => {
    const name = el('input', { type: 'text', value: label, title: 'rename' });
    name.dataset.kind = kind;
    name.onchange = () => {
      if (!name.value.trim() || !onRename(name.value.trim())) {
        name.value = label;
        setStatus(`"${name.value}" is empty or taken`, true);
        return;
      }
      changed();
    };
    const remove = el('button', { textContent: '✕', title: 'delete' });
    remove.onclick = () => {
      onDelete();
      changed();
    };
    return el('tr', {}, el('td', {}, name), el('td', { className: 'xyz', textContent: xyz }), el('td', {}, remove));
  };

  const pointTable = (title: string, list: Plan['fiducials'], kind: string) => {
    const table = el('table', { className: 'points', id: `${kind}-table` });
    list.forEach((p, i) =>
      table.append(
        row(
          p.label,
          fmtXyz(p.p_lps_mm),
          (s) => !list.some((q, j) => j !== i && q.label === s) && ((p.label = s), true),
          () => list.splice(i, 1),
          kind,
        ),
      ),
    );
    return [el('h2', { textContent: `${title} (${list.length})` }), table];
  };

  const render = () => {
    lists.replaceChildren(
      ...pointTable('Fiducials', state.plan.fiducials, 'fiducial'),
      ...pointTable('Targets', state.plan.targets, 'target'),
      el('h2', { textContent: `Trajectories (${state.plan.trajectories.length})` }),
    );
    const table = el('table', { className: 'points', id: 'trajectory-table' });
    state.plan.trajectories.forEach((t, i) =>
      table.append(
        row(
          t.label,
          `${fmtXyz(t.entry_lps_mm, 0)} → ${fmtXyz(t.target_lps_mm, 0)}`,
          (s) => !state.plan.trajectories.some((q, j) => j !== i && q.label === s) && ((t.label = s), true),
          () => state.plan.trajectories.splice(i, 1),
          'trajectory',
        ),
      ),
    );
    lists.append(table);
    if (state.pendingEntry) lists.append(el('div', { className: 'note', textContent: `Entry at ${fmtXyz(state.pendingEntry)}: click the target.` }));
  };

  saveButton.onclick = async () => {
    try {
      const reply = await postJson<{ saved: string; fiducials: number; targets: number; trajectories: number }>('/api/plan', state.plan);
      state.dirty = false;
      state.saves++;
      setStatus(`saved ${reply.fiducials} fiducials, ${reply.targets} targets, ${reply.trajectories} trajectories`);
      saveNote.textContent = `Saved to ${reply.saved}`;
    } catch (e) {
      setStatus(`not saved: ${(e as Error).message}`, true);
    }
  };
  window.addEventListener('beforeunload', (e) => {
    if (state.dirty) e.preventDefault();
  });

  panel.replaceChildren(
    windowControls(viewer),
    surfaceControls(viewer),
    toolBox,
    lists,
    el('p', {}, saveButton),
    saveNote,
    el('p', { className: 'note', textContent: 'Coordinates are patient LPS millimetres, as in DICOM; the file is a Slicer markups file.' }),
  );
  render();
  drawPlan(viewer, state.plan);

  // A click (not a drag) on a slice places a point where the slices then cross.
  let down: { x: number; y: number } | null = null;
  viewer.canvas.addEventListener('pointerdown', (e) => {
    down = e.button === 0 ? { x: e.clientX, y: e.clientY } : null;
  });
  viewer.canvas.addEventListener('pointerup', (e) => {
    if (!down || Math.hypot(e.clientX - down.x, e.clientY - down.y) > 4) return;
    down = null;
    const view = viewer.viewAt(e.clientX, e.clientY);
    if (state.tool === 'look' || !view || view === 'render') return;
    // The point under the pointer itself, not the crosshair (which NiiVue moves in its own time).
    const p = viewer.pointAt(e.clientX, e.clientY);
    if (!p) return;
    {
      if (state.tool === 'fiducial') state.plan.fiducials.push({ label: nextLabel('F', state.plan.fiducials), p_lps_mm: p });
      else if (state.tool === 'target') state.plan.targets.push({ label: nextLabel('T', state.plan.targets), p_lps_mm: p });
      else if (!state.pendingEntry) state.pendingEntry = p;
      else {
        state.plan.trajectories.push({ label: nextLabel('Path', state.plan.trajectories), entry_lps_mm: state.pendingEntry, target_lps_mm: p });
        state.pendingEntry = null;
      }
      changed();
    }
  });
  setStatus(`${state.plan.fiducials.length} fiducials, ${state.plan.targets.length} targets, ${state.plan.trajectories.length} trajectories`);
  return state;
}
