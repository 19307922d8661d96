// SPDX-License-Identifier: BSD-3-Clause
// Small DOM helpers shared by the planner and the navigator.
import type { Vec3 } from './geometry';
import type { Viewer } from './viewer';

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
export function windowControls(viewer: Viewer): HTMLElement {
  const range = viewer.ct.range;
  const minInput = el('input', { type: 'number', step: '10', id: 'window-min' });
  const maxInput = el('input', { type: 'number', step: '10', id: 'window-max' });
  const refresh = () => {
    const w = viewer.window();
    minInput.value = w.min.toFixed(0);
    maxInput.value = w.max.toFixed(0);
  };
  const apply = () => viewer.setWindow(Number(minInput.value), Number(maxInput.value));
  minInput.onchange = apply;
  maxInput.onchange = apply;
  const preset = (name: string, level: number, width: number) =>
    el('button', {
      textContent: name,
      onclick: () => {
        viewer.setWindow(level - width / 2, level + width / 2);
        refresh();
      },
    });
  refresh();
  // NiiVue changes the window on a right-button drag: keep the numbers true.
  viewer.nv.onIntensityChange = () => refresh();
  return el(
    'fieldset',
    {},
    el('legend', { textContent: 'Window (HU)' }),
    el('label', {}, 'from ', minInput, ' to ', maxInput),
    el('div', {}, preset('Bone', 500, 2000), ' ', preset('Soft tissue', 40, 400), ' ', preset('Plastic', -200, 1200)),
    el('div', { className: 'note', textContent: `CT values ${range.min.toFixed(0)} to ${range.max.toFixed(0)}; right-drag on a slice also sets the window.` }),
  );
}
