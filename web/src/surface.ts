// SPDX-License-Identifier: BSD-3-Clause
// The CT's isosurface in the views, at a threshold the user sets: the server contours the CT (VTK's
// flying edges) and sends the triangles; a low threshold shows how touching objects (rice around a
// LEGO phantom, a table under a patient) merge into one surface with what should stand alone.
import { lpsArrayToRas } from './geometry';
import { PALETTE } from './palette';
import { el, setStatus } from './ui';
import type { Viewer } from './viewer';

/** The server's binary mesh: uint32 point count, uint32 triangle count, float32 LPS xyz, uint32 ijk. */
export function parseSurface(buffer: ArrayBuffer): { pts: Float32Array; tris: Uint32Array } {
  if (buffer.byteLength < 8) throw new Error(`a surface of ${buffer.byteLength} bytes is too short`);
  const [points, triangles] = new Uint32Array(buffer, 0, 2);
  const expected = 8 + 12 * points + 12 * triangles;
  if (buffer.byteLength !== expected) throw new Error(`the surface holds ${buffer.byteLength} bytes; ${points} points and ${triangles} triangles need ${expected}`);
  const pts = lpsArrayToRas(new Float32Array(buffer.slice(8, 8 + 12 * points)));
  const tris = new Uint32Array(buffer.slice(8 + 12 * points));
  return { pts, tris };
}

export function surfaceControls(viewer: Viewer): HTMLElement {
  const show = el('input', { type: 'checkbox', id: 'show-surface' });
  const threshold = el('input', { type: 'number', step: '50', value: '-300', id: 'surface-threshold' });
  const slider = el('input', { type: 'range', min: '-1000', max: '1500', step: '50', value: '-300', id: 'surface-slider' });
  const info = el('div', { className: 'note', id: 'surface-info', textContent: 'off' });
  let request = 0;
  const refresh = async () => {
    const mine = ++request;
    if (!show.checked) {
      viewer.setMeshArrays('surface', new Float32Array(), new Uint32Array(), [0, 0, 0, 0]);
      viewer.nv.setMeshThicknessOn2D(viewer.defaultMeshThickness);
      info.textContent = 'off';
      return;
    }
    info.textContent = `contouring at ${threshold.value} HU…`;
    try {
      const response = await fetch(`/api/isosurface?threshold=${encodeURIComponent(threshold.value)}`, { cache: 'no-store' });
      if (!response.ok) throw new Error((await response.json()).error ?? `HTTP ${response.status}`);
      const mesh = parseSurface(await response.arrayBuffer());
      if (mine !== request) return; // a newer threshold is on its way
      // On the slices the surface shows as its outline near each slice, not as a whole over them.
      viewer.nv.setMeshThicknessOn2D(2);
      viewer.setMeshArrays('surface', mesh.pts, mesh.tris, PALETTE.surface);
      info.textContent = `${threshold.value} HU: ${mesh.tris.length / 3} triangles`;
    } catch (e) {
      info.textContent = `no surface: ${(e as Error).message}`;
      setStatus(info.textContent, true);
    }
  };
  show.onchange = refresh;
  threshold.onchange = () => {
    slider.value = threshold.value;
    void refresh();
  };
  slider.onchange = () => {
    threshold.value = slider.value;
    void refresh();
  };
  return el('fieldset', {}, el('legend', { textContent: 'CT surface (isosurface)' }), el('label', {}, show, ' show at '), threshold, ' HU', el('div', {}, slider), info);
}
