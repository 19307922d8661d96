// SPDX-License-Identifier: BSD-3-Clause
// The colours of what the views draw, shared by both renderers (NiiVue's meshes take RGBA bytes,
// Canvas 2D takes CSS), so a fiducial or the pointer looks the same whichever draws it. The tests
// find the pointer on a canvas by its colour.
export type Rgba = [number, number, number, number];

export const PALETTE = {
  fiducial: [64, 200, 255, 255],
  target: [255, 70, 70, 255],
  trajectory: [90, 230, 120, 255],
  bead: [255, 140, 0, 255],
  holder: [200, 120, 255, 160],
  guide: [120, 200, 255, 255],
  workspace: [160, 160, 160, 255],
  pointer: [255, 215, 40, 255],
  surface: [230, 220, 200, 255],
  sagittal: [255, 110, 90, 255],
  coronal: [80, 220, 120, 255],
  axial: [80, 160, 255, 255],
} satisfies Record<string, Rgba>;

export const css = (c: Rgba): string => `rgb(${c[0]},${c[1]},${c[2]})`;
