// SPDX-License-Identifier: BSD-3-Clause
// The needle robot's panel, on the planner's page: detect the holder's beads (drawn in the slices
// and in 3D, with the holder as a cylinder and the robot's working region as a box), pick a
// planned path, see whether the robot can reach it and why not, align, and watch the holder move:
// its pose comes from the robot over the network, polled from the server a few times a second.
import { getJson, postJson } from './api';
import { MeshBuilder, lpsToRas, type Vec3 } from './geometry';
import { PALETTE } from './palette';
import type { PlannerState } from './planner';
import type { Matrix4, PathCheck, RobotDetection, RobotPageState, RobotRescan, Session, Trajectory } from './protocol';
import { el, fmtXyz, setStatus } from './ui';
import type { Viewer } from './viewer';

export interface RobotPanel {
  detection: RobotDetection | null;
  check: PathCheck | null;
  state: RobotPageState | null;
  rescan: RobotRescan | null;
  polls: number;
  holderDraws: number;
}

/** A point of a holder-frame position carried by a row-major 4x4. */
function apply(T: Matrix4, p: Vec3): Vec3 {
  return [0, 1, 2].map((r) => T[4 * r] * p[0] + T[4 * r + 1] * p[1] + T[4 * r + 2] * p[2] + T[4 * r + 3]) as Vec3;
}

/** The holder as a cylinder and the needle's line beyond it, in RAS for the viewer. */
function holderMesh(T: Matrix4, radius: number, length: number): MeshBuilder {
  const m = new MeshBuilder();
  m.frustum(lpsToRas(apply(T, [0, 0, -length / 2])), lpsToRas(apply(T, [0, 0, length / 2])), radius, radius, 24);
  m.frustum(lpsToRas(apply(T, [0, 0, length / 2])), lpsToRas(apply(T, [0, 0, -150])), 0.6, 0.6);
  return m;
}

/** The working region's 12 edges as thin rods (corners x fastest, then y, then z). */
function boxMesh(corners: Vec3[]): MeshBuilder {
  const m = new MeshBuilder();
  for (let i = 0; i < 8; i++)
    for (const bit of [1, 2, 4]) if (!(i & bit)) m.frustum(lpsToRas(corners[i]), lpsToRas(corners[i | bit]), 0.4, 0.4, 6);
  return m;
}

function beadMesh(beads: Vec3[]): MeshBuilder {
  const m = new MeshBuilder();
  for (const b of beads) m.sphere(lpsToRas(b), 0.8, 6, 8);
  return m;
}

export function startRobotPanel(viewer: Viewer, session: Session, planner: PlannerState): RobotPanel {
  const panel: RobotPanel = { detection: null, check: null, state: null, rescan: null, polls: 0, holderDraws: 0 };
  const address = (session.robot as { address?: string } | undefined)?.address ?? '?';
  const status = el('div', { id: 'robot-status', textContent: `robot ${address}` });
  const detected = el('div', { id: 'robot-detection', className: 'note' });
  const paths = el('select', { id: 'robot-path' });
  const verdict = el('div', { id: 'robot-check-result', className: 'note' });
  const phase = el('div', { id: 'robot-phase' });
  const rescanned = el('div', { id: 'robot-rescan-result', className: 'note' });
  const button = (id: string, text: string, action: () => Promise<void>) =>
    el('button', {
      id,
      textContent: text,
      onclick: () => {
        action().catch((e: Error) => setStatus(`${text}: ${e.message}`, true));
      },
    });

  let shownPaths = '';
  const refreshPaths = () => {
    const labels = planner.plan.trajectories.map((t) => t.label).join('\n');
    if (labels === shownPaths) return;
    shownPaths = labels;
    const chosen = paths.value;
    paths.replaceChildren(...planner.plan.trajectories.map((t) => el('option', { value: t.label, textContent: t.label })));
    if (planner.plan.trajectories.some((t) => t.label === chosen)) paths.value = chosen;
  };
  const chosenPath = (): Trajectory => {
    const t = planner.plan.trajectories.find((p) => p.label === paths.value);
    if (!t) throw new Error('plan a trajectory first (the planner: entry, then target)');
    return t;
  };

  const detect = async () => {
    setStatus('detecting the beads ...');
    const d = await postJson<RobotDetection>('/api/robot/detect', {});
    panel.detection = d;
    viewer.setMesh('beads', beadMesh(d.beads_lps_mm), PALETTE.bead, false);
    viewer.setMesh('workspace', boxMesh(d.workspace_lps_mm), PALETTE.workspace, false);
    viewer.setMesh('holder', holderMesh(d.T_image_holder, d.holder.radius_mm, d.holder.length_mm), PALETTE.holder);
    detected.textContent =
      `${d.matched} of ${d.model_points} beads matched (${d.beads_lps_mm.length} candidates), RMS ${d.rms_mm.toFixed(3)} mm; ` +
      `the next labelling ${d.second_best.matched} at ${d.second_best.rms_mm.toFixed(3)} mm` +
      (d.warnings.length ? `. Warning: ${d.warnings.join('; ')}` : '');
    setStatus('detected: the robot is registered to the CT');
  };
  const check = async () => {
    const c = await postJson<PathCheck>('/api/robot/check', chosenPath());
    panel.check = c;
    verdict.textContent = c.reachable
      ? `reachable: joints ${fmtXyz(c.joints_mm.slice(0, 3) as Vec3, 2)}, ${c.joints_mm[3].toFixed(2)} mm; expected error at the target ${c.predicted_tre_mm?.toFixed(3) ?? '?'} mm`
      : `not reachable: ${c.reason}; the nearest command leaves the target ${c.residual_offset_mm.toFixed(1)} mm off the axis`;
    verdict.style.color = c.reachable ? '' : 'var(--warn)';
  };
  const align = async () => {
    const c = await postJson<PathCheck>('/api/robot/align', chosenPath());
    panel.check = c;
    setStatus(`aligning to ${c.label} ...`);
  };
  const rescan = async () => {
    setStatus('scanning again at the pose reached ...');
    const r = await postJson<RobotRescan>('/api/robot/rescan', {});
    panel.rescan = r;
    viewer.setMesh('rescan-beads', beadMesh(r.beads_lps_mm), PALETTE.trajectory);
    rescanned.textContent = `the rescan: ${r.matched} beads, RMS ${r.rms_mm.toFixed(3)} mm; its axis ${r.achieved.angle_deg.toFixed(3)} deg and ${r.achieved.target_offset_mm.toFixed(3)} mm from the path at the target`;
    setStatus('rescanned');
  };

  let lastPose = '';
  let lastPhase = '';
  const poll = async () => {
    try {
      const s = await getJson<RobotPageState>('/api/robot/state');
      panel.state = s;
      panel.polls++;
      status.textContent = `robot ${s.address}: ${s.connected ? (s.robot_state ?? 'connected') : 'not connected (detect connects)'}, joints ${s.joints_mm.map((q) => q.toFixed(2)).join(', ')} mm`;
      phase.textContent = s.message ? `${s.phase}: ${s.message}` : s.phase;
      phase.style.color = s.phase === 'failed' ? 'var(--warn)' : '';
      if (s.phase !== lastPhase && lastPhase === 'aligning') setStatus(s.message, s.phase === 'failed');
      lastPhase = s.phase;
      const pose = s.T_image_holder_live ? s.T_image_holder_live.map((v) => v.toFixed(3)).join(',') : '';
      if (pose && pose !== lastPose && panel.detection && s.T_image_holder_live) {
        lastPose = pose;
        panel.holderDraws++;
        viewer.setMesh('holder', holderMesh(s.T_image_holder_live, panel.detection.holder.radius_mm, panel.detection.holder.length_mm), PALETTE.holder);
      }
      refreshPaths();
    } catch (e) {
      status.textContent = `robot ${address}: the server did not answer (${(e as Error).message})`;
    }
    setTimeout(poll, 200);
  };

  document.getElementById('mode-title')!.textContent = `Needle robot on ${session.ct.name}`;
  document.getElementById('panel')!.append(
    el(
      'fieldset',
      { id: 'robot-panel' },
      el('legend', { textContent: 'Needle robot' }),
      status,
      el('p', {}, button('robot-detect', 'Detect beads', detect)),
      detected,
      el('label', {}, 'Path ', paths),
      el('p', {}, button('robot-check', 'Check reach', check), ' ', button('robot-align', 'Align', align), ' ', button('robot-rescan', 'Rescan (simulated)', rescan)),
      verdict,
      phase,
      rescanned,
      el('div', { className: 'note', textContent: 'Save the plan after editing a path; the robot moves the holder onto it, and the needle then advances by hand.' }),
    ),
  );
  refreshPaths();
  void poll();
  return panel;
}
