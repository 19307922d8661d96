// SPDX-License-Identifier: BSD-3-Clause
// Small DOM helpers shared by the planner and the navigator.
import type { Vec3 } from './geometry';

/** What the window controls set: the CT's window (min and max shown, HU). */
export interface WindowTarget {
  readonly range: { min: number; max: number };
  window(): { min: number; max: number };
  setWindow(min: number, max: number): void;
  /** Called when the window changes from elsewhere (a drag on a view). */
  onWindowChange: (() => void) | null;
}

/** The window alone, for views that keep no volume of their own (a browser without WebGL). */
export class PlainWindow implements WindowTarget {
  readonly range: { min: number; max: number };
  private current: { min: number; max: number };
  onWindowChange: (() => void) | null = null;
  constructor(initial: { min: number; max: number }, range: { min: number; max: number }) {
    this.current = { ...initial };
    this.range = range;
  }
  window() {
    return { ...this.current };
  }
  setWindow(min: number, max: number): void {
    if (max > min) this.current = { min, max };
  }
}

export function el<K extends keyof HTMLElementTagNameMap>(tag: K, props: Partial<HTMLElementTagNameMap[K]> = {}, ...children: Array<Node | string>) {
  const node = document.createElement(tag);
  Object.assign(node, props);
  for (const c of children) node.append(c);
  return node;
}

export function setStatus(text: string, isError = false): void {
  const status = document.getElementById('status')!;
  status.textContent = text;
  status.style.color = isError ? 'var(--warn)' : '';
}

export const fmtXyz = (p: Vec3, digits = 1): string => p.map((v) => v.toFixed(digits)).join(', ');

/** Window/level controls with presets, and the range the CT holds. */
export function windowControls(viewer: WindowTarget, changed: () => void = () => {}): HTMLElement {
  const range = viewer.range;
  const minInput = el('input', { type: 'number', step: '10', id: 'window-min' });
  const maxInput = el('input', { type: 'number', step: '10', id: 'window-max' });
  const refresh = () => {
    const w = viewer.window();
    minInput.value = w.min.toFixed(0);
    maxInput.value = w.max.toFixed(0);
  };
  const apply = () => {
    viewer.setWindow(Number(minInput.value), Number(maxInput.value));
    changed();
  };
  minInput.onchange = apply;
  maxInput.onchange = apply;
  const preset = (name: string, level: number, width: number) =>
    el('button', {
      textContent: name,
      onclick: () => {
        viewer.setWindow(level - width / 2, level + width / 2);
        refresh();
        changed();
      },
    });
  refresh();
  // A right-button drag on a view changes the window too: keep the numbers true.
  viewer.onWindowChange = () => refresh();
  return el(
    'fieldset',
    {},
    el('legend', { textContent: 'Window (HU)' }),
    el('label', {}, 'from ', minInput, ' to ', maxInput),
    el('div', {}, preset('Bone', 500, 2000), ' ', preset('Soft tissue', 40, 400), ' ', preset('Plastic', -200, 1200)),
    el('div', { className: 'note', textContent: `CT values ${range.min.toFixed(0)} to ${range.max.toFixed(0)}; right-drag on a slice also sets the window.` }),
  );
}
