// SPDX-License-Identifier: BSD-3-Clause
// The guided workflows in the navigation page: pivot calibration, touching the fiducials, tracing
// the surface, and the accuracy check. The server runs them (the same estimators as the command
// line); the page sends what the user asks for and shows what the server reports: progress, the
// numbers, and the reason when it refuses. The panel is built once and its text updated, so the
// buttons stay put under the 60 Hz state stream.
import type { DemoStatus, Plan, StepState, WorkflowStatus } from './protocol';
import { type Vec3 } from './geometry';
import { el, fmtXyz } from './ui';

const MARK: Record<StepState, string> = { pending: '·', running: '…', computing: '…', done: '✓', refused: '✗' };
const mm = (v: number | null | undefined, digits = 2) => (v === null || v === undefined ? '?' : `${v.toFixed(digits)} mm`);
const percent = (f: number) => `${Math.round(100 * f)} %`;

export interface WorkflowPanel {
  element: HTMLElement;
  update: (status: WorkflowStatus | undefined, demo: DemoStatus | undefined) => void;
  showError: (text: string) => void;
}

export function workflowPanel(plan: Plan, send: (command: object) => void): WorkflowPanel {
  const act = (action: string, extra: object = {}) => send({ command: 'workflow', action, ...extra });
  const button = (id: string, text: string, action: string, extra: () => object = () => ({})) =>
    el('button', {
      id,
      textContent: text,
      onclick: () => {
        error.textContent = '';
        act(action, extra());
      },
    });
  const line = (id: string) => el('div', { className: 'step', id });
  const error = el('div', { className: 'note error', id: 'wf-error' });

  const pivotLine = line('wf-pivot');
  const regLine = line('wf-registration');
  const regTable = el('table', { className: 'points', id: 'registration-table' });
  const regNote = el('div', {
    className: 'note',
    id: 'wf-fre-note',
    textContent:
      'A small FRE does not mean a small TRE: FRE measures how well the fiducials fit each other, not how far the targets are off. ' +
      'Errors that move every fiducial alike (a miscalibrated tip, a shifted reference) leave FRE small and move every target. Check the accuracy on a known point.',
  });
  const surfaceLine = line('wf-surface');
  const accuracyLine = line('wf-accuracy');
  const checks = el('table', { className: 'points', id: 'accuracy-table' });
  const demoLine = el('div', { className: 'note', id: 'wf-demo' });
  const pointChoice = el('select', { id: 'wf-accuracy-point' });
  for (const p of [...plan.targets, ...plan.trajectories.map((t) => ({ label: t.label })), ...plan.fiducials])
    pointChoice.append(el('option', { value: p.label, textContent: p.label }));

  const element = el(
    'fieldset',
    { id: 'workflow' },
    el('legend', { textContent: 'Session' }),
    el('div', { className: 'row' }, el('strong', { textContent: 'Pivot calibration ' }), button('wf-pivot-start', 'Start', 'pivot.start'), ' ', button('wf-pivot-finish', 'Compute', 'pivot.finish')),
    pivotLine,
    el('div', { className: 'row' }, el('strong', { textContent: 'Registration ' }), button('wf-reg-start', 'Touch fiducials', 'registration.start'), ' ',
       button('wf-reg-skip', 'Skip', 'registration.skip'), ' ', button('wf-reg-accept', 'Accept', 'registration.accept')),
    regLine,
    regTable,
    regNote,
    el('div', { className: 'row' }, el('strong', { textContent: 'Surface ' }), button('wf-surface-start', 'Trace', 'surface.start'), ' ', button('wf-surface-finish', 'Register', 'surface.finish')),
    surfaceLine,
    el('div', { className: 'row' }, el('strong', { textContent: 'Accuracy ' }), pointChoice, ' ', button('wf-accuracy-start', 'Check', 'accuracy.start', () => ({ label: pointChoice.value }))),
    accuracyLine,
    checks,
    el('div', { className: 'row' }, button('wf-cancel', 'Cancel the step', 'cancel')),
    error,
    demoLine,
  );

  let last = '';
  let lastDraw = 0;
  let latest: [WorkflowStatus | undefined, DemoStatus | undefined] = [undefined, undefined];
  let trailing: ReturnType<typeof setTimeout> | null = null;
  const update = (w: WorkflowStatus | undefined, demo: DemoStatus | undefined) => {
    if (!w) return;
    latest = [w, demo];
    const key = JSON.stringify([w, demo]);
    const now = performance.now();
    if (key === last) return;
    // At most 10 updates a second; one held back is shown when its turn comes, so the panel never
    // stays on an older state than the last one received.
    if (now - lastDraw < 100) {
      trailing ??= setTimeout(() => {
        trailing = null;
        update(...latest);
      }, 100 - (now - lastDraw));
      return;
    }
    last = key;
    lastDraw = now;
    const p = w.pivot;
    pivotLine.className = `step ${p.state}`;
    pivotLine.textContent =
      `${MARK[p.state]} ` +
      (p.state === 'running'
        ? `pivot the pointer in a divot: ${p.poses} poses, ${p.rotation_span_deg.toFixed(0)}° of rotation, ${p.seconds.toFixed(1)} s. ${p.message}`
        : p.state === 'done'
          ? `tip ${fmtXyz(p.p_tool_tip_mm!)} mm, RMS ${mm(p.rms_mm)} over ${p.poses_used} poses, ${p.rotation_span_deg.toFixed(0)}° of rotation`
          : p.state === 'refused'
            ? p.message
            : w.tip_known
              ? 'tip known (given); pivot again to recalibrate'
              : 'the tip is not known yet');

    const r = w.registration;
    regLine.className = `step ${r.state}`;
    const fre = r.fre_mm === null ? '' : ` FRE ${mm(r.fre_mm)} (FLE estimate ${mm(r.fle_estimate_mm)}).`;
    regLine.textContent =
      `${MARK[r.state]} ` +
      (r.state === 'running' ? `${r.message} (${percent(r.hold_progress)} held).${fre}` : r.state === 'pending' ? (w.registered ? `registered (${w.registered_by})` : 'not registered') : `${r.message}${r.state === 'done' ? '' : fre}`);
    const rows: HTMLElement[] = [];
    r.fiducials.forEach((f, i) => {
      const now = r.state === 'running' && i === r.current;
      const redo = el('button', { textContent: 'redo', className: 'small', onclick: () => act('registration.start', { label: f.label }) });
      rows.push(
        el(
          'tr',
          { className: now ? 'current' : '' },
          el('td', { textContent: f.label }),
          el('td', { className: 'xyz', textContent: f.touched ? `✓ residual ${mm(f.residual_mm)}` : now ? `← touch now (${percent(r.hold_progress)})` : '·' }),
          el('td', {}, ...(f.touched ? [redo] : [])),
        ),
      );
    });
    if (r.fre_mm !== null) {
      for (const t of r.targets) {
        const truth = demo?.truth.targets?.find((x) => x.label === t.label);
        rows.push(
          el('tr', {}, el('td', { textContent: t.label }),
             el('td', { className: 'xyz', textContent: `predicted TRE ${mm(t.predicted_tre_mm)}${truth ? ` · true (simulation) ${mm(truth.true_tre_mm)}` : ''}` }), el('td')),
        );
      }
      for (const warning of r.warnings) rows.push(el('tr', {}, el('td', { colSpan: 3, className: 'note', textContent: `warning: ${warning}` })));
    }
    if (r.rejected_touches > 0) {
      const touches = r.rejected_touches === 1 ? '1 touch' : `${r.rejected_touches} touches`;
      rows.push(el('tr', {}, el('td', { colSpan: 3, className: 'note', textContent: `${touches} refused: not where the plan's distances put that fiducial` })));
    }
    regTable.replaceChildren(...rows);
    regNote.hidden = r.fre_mm === null;

    const s = w.surface;
    surfaceLine.className = `step ${s.state}`;
    surfaceLine.textContent =
      `${MARK[s.state]} ` +
      (s.state === 'running'
        ? `${s.message}: ${s.samples} samples`
        : s.state === 'computing'
          ? `${s.message} (${percent(s.search_progress)} of rotations settled)`
          : s.state === 'pending'
            ? s.model_available
              ? `the CT's surface is ready; a tracing must cover at least ${percent(s.min_coverage)} of it`
              : s.message || "building the CT's surface…"
            : s.message) +
      (s.coverage !== null && s.state !== 'running' ? ` [coverage ${percent(s.coverage)}, ${s.points} points]` : '');

    const a = w.accuracy;
    accuracyLine.className = `step ${a.state}`;
    accuracyLine.textContent = `${MARK[a.state]} ` + (a.state === 'running' ? `${a.message} (${percent(a.hold_progress)} held)` : a.state === 'pending' ? 'touch a known point to see the error' : a.message);
    checks.replaceChildren(
      ...a.checks
        .slice(-5)
        .reverse()
        .map((c) => el('tr', {}, el('td', { textContent: c.label }), el('td', { className: 'xyz', textContent: `${mm(c.error_mm)} (${fmtXyz(c.error_lps, 2)} LPS)` }))),
    );

    const camera = demo?.camera
      ? ` · camera calibrated on ${demo.camera.views} views of a ${demo.camera.board}: RMS ${demo.camera.rms_px.toFixed(2)} px, fx ${demo.camera.fx_error_percent.toFixed(2)} % off the simulation's`
      : '';
    demoLine.textContent = demo
      ? `Demo: ${demo.phase === 'failed' ? `stopped: ${demo.failure}` : demo.phase === 'waiting' ? 'the session starts when a page opens' : `scripted ${demo.phase}`}${camera}` +
        (demo.truth.tip_error_mm !== undefined ? ` · true tip error ${mm(demo.truth.tip_error_mm)}` : '')
      : '';
  };
  return { element, update, showError: (text: string) => (error.textContent = text) };
}
