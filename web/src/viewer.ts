// SPDX-License-Identifier: BSD-3-Clause
// The CT in NiiVue: axial, coronal and sagittal slices and a 3D view (volume rendering) in one
// canvas, window/level, and named meshes (plan markers, tools) drawn in every view.
import { DRAG_MODE, MULTIPLANAR_TYPE, NVMesh, Niivue, SHOW_RENDER, SLICE_TYPE } from '@niivue/niivue';
import type { CtDescription } from './protocol';
import { type MeshBuilder, type Vec3, lpsToRas, rasToLps } from './geometry';
import type { WindowTarget } from './ui';

export type ViewKind = 'axial' | 'coronal' | 'sagittal' | 'render';

const KIND_OF: Record<number, ViewKind> = {
  [SLICE_TYPE.AXIAL]: 'axial',
  [SLICE_TYPE.CORONAL]: 'coronal',
  [SLICE_TYPE.SAGITTAL]: 'sagittal',
  [SLICE_TYPE.RENDER]: 'render',
};

export interface ViewerOptions {
  /** How far (mm) from a slice a mesh still shows on it; Infinity shows whole meshes. */
  meshThicknessOn2D: number;
}

export class Viewer implements WindowTarget {
  readonly nv: Niivue;
  readonly canvas: HTMLCanvasElement;
  readonly ct: CtDescription;
  /** The mode's own choice of how far from a slice meshes show (a surface display narrows it). */
  readonly defaultMeshThickness: number;
  private meshes = new Map<string, NVMesh>();

  private constructor(nv: Niivue, canvas: HTMLCanvasElement, ct: CtDescription, meshThickness: number) {
    this.nv = nv;
    this.canvas = canvas;
    this.ct = ct;
    this.defaultMeshThickness = meshThickness;
    nv.onIntensityChange = () => this.onWindowChange?.();
  }

  onWindowChange: (() => void) | null = null;

  get range(): { min: number; max: number } {
    return this.ct.range;
  }

  static async create(canvas: HTMLCanvasElement, ct: CtDescription, options: ViewerOptions): Promise<Viewer> {
    const nv = new Niivue({
      backColor: [0.05, 0.06, 0.07, 1],
      show3Dcrosshair: true,
      multiplanarShowRender: SHOW_RENDER.ALWAYS,
      multiplanarLayout: MULTIPLANAR_TYPE.GRID,
      dragMode: DRAG_MODE.contrast,
      meshThicknessOn2D: options.meshThicknessOn2D,
      isOrientCube: true,
      dragAndDropEnabled: false,
      logLevel: 'warn',
      loadingText: `loading ${ct.name} ...`,
    });
    await nv.attachToCanvas(canvas);
    nv.setSliceType(SLICE_TYPE.MULTIPLANAR);
    await nv.loadVolumes([{ url: ct.url, name: 'ct.nii', colormap: 'gray', cal_min: ct.window.min, cal_max: ct.window.max }]);
    nv.setCrosshairColor([1, 0.85, 0.1, 0.9]);
    return new Viewer(nv, canvas, ct, options.meshThicknessOn2D);
  }

  /** Draws at this fraction of the display's pixels (1: full; 0.5 draws a quarter of them, which
   * a machine drawing WebGL on its CPU needs). */
  setDrawingScale(scale: number): void {
    this.nv.opts.forceDevicePixelRatio = scale * window.devicePixelRatio;
    this.nv.resizeListener();
  }

  /** Shows or hides the 3D view beside the three slices. */
  show3d(on: boolean): void {
    this.nv.opts.multiplanarShowRender = on ? SHOW_RENDER.ALWAYS : SHOW_RENDER.NEVER;
    this.nv.drawScene();
  }

  /** The layouts a "next view" key steps through: the three slices with 3D, 3D alone, axial alone. */
  static readonly LAYOUTS = ['multiplanar', 'render', 'axial'] as const;
  layout: (typeof Viewer.LAYOUTS)[number] = 'multiplanar';

  nextLayout(): void {
    this.layout = Viewer.LAYOUTS[(Viewer.LAYOUTS.indexOf(this.layout) + 1) % Viewer.LAYOUTS.length];
    const types = { multiplanar: SLICE_TYPE.MULTIPLANAR, render: SLICE_TYPE.RENDER, axial: SLICE_TYPE.AXIAL };
    this.nv.setSliceType(types[this.layout]);
  }

  get volume() {
    return this.nv.volumes[0];
  }

  window(): { min: number; max: number } {
    return { min: this.volume.cal_min ?? 0, max: this.volume.cal_max ?? 0 };
  }

  /** While another renderer draws the slices, a new window waits here until WebGL shows again
   * (uploading the whole volume again is slow on software WebGL). */
  private windowPending = false;
  deferWindow = false;

  setWindow(min: number, max: number): void {
    if (!(max > min)) return;
    this.volume.cal_min = min;
    this.volume.cal_max = max;
    if (this.deferWindow) {
      this.windowPending = true;
      return;
    }
    this.nv.updateGLVolume();
  }

  /** Shows a window that was set while deferred. */
  applyPendingWindow(): void {
    if (!this.windowPending) return;
    this.windowPending = false;
    this.nv.updateGLVolume();
  }

  /** The crosshair (where the three slices cross), patient LPS mm. */
  crosshairLps(): Vec3 {
    return rasToLps(this.nv.frac2mm(this.nv.scene.crosshairPos));
  }

  /** Moves the three slices to cross at p (clamped to the volume); draws unless told not to. */
  setCrosshairLps(p: Vec3, draw = true): void {
    const frac = this.nv.mm2frac(lpsToRas(p));
    const clamped = [0, 1, 2].map((i) => Math.min(1, Math.max(0, frac[i])));
    this.nv.scene.crosshairPos = clamped as unknown as typeof this.nv.scene.crosshairPos;
    if (draw) this.nv.drawScene();
  }

  /** The voxel indices (i, j, k) of the slices shown, in the volume as served (its own grid,
   * from the patient position: NiiVue's fractions run along its RAS-reoriented copy). */
  sliceVoxels(): Vec3 {
    const p = this.crosshairLps();
    const { origin_lps_mm: o, spacing_mm: s, direction: d } = this.ct;
    const r: Vec3 = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    // direction is row-major with the i, j, k axes as columns: index = D^T r / spacing.
    return [0, 1, 2].map((c) => Math.round((d[c] * r[0] + d[3 + c] * r[1] + d[6 + c] * r[2]) / s[c])) as Vec3;
  }

  /** Replaces the mesh of that name (built in RAS by a MeshBuilder), or hides it when empty. */
  setMesh(name: string, mesh: MeshBuilder, rgba: [number, number, number, number], draw = true): void {
    this.setMeshArrays(name, mesh.pts, mesh.tris, rgba, draw);
  }

  /** The same from packed arrays: RAS x, y, z per point, three indices per triangle. */
  setMeshArrays(name: string, pts: ArrayLike<number>, tris: ArrayLike<number>, rgba: [number, number, number, number], draw = true): void {
    const mesh = { pts, tris };
    const old = this.meshes.get(name);
    if (mesh.tris.length === 0) {
      if (old) old.visible = false;
      if (draw) this.nv.drawScene();
      return;
    }
    const gl = this.nv.gl as WebGL2RenderingContext;
    if (old && old.pts.length === mesh.pts.length && old.tris && old.tris.length === mesh.tris.length) {
      // Same topology (a tool that moved): new positions only.
      old.pts = new Float32Array(mesh.pts);
      old.rgba255 = new Uint8Array(rgba);
      old.visible = true;
      old.updateMesh(gl);
      if (draw) this.nv.drawScene();
      return;
    }
    if (old) this.nv.removeMesh(old);
    const created = new NVMesh(new Float32Array(mesh.pts), new Uint32Array(mesh.tris), name, new Uint8Array(rgba), rgba[3] / 255, true, gl);
    this.meshes.set(name, created);
    this.nv.addMesh(created);
  }

  /** The patient point (LPS mm) under a point of the page (client pixels) on a slice view, or null. */
  pointAt(clientX: number, clientY: number): Vec3 | null {
    const box = this.canvas.getBoundingClientRect();
    const x = ((clientX - box.left) * this.canvas.width) / box.width;
    const y = ((clientY - box.top) * this.canvas.height) / box.height;
    const frac = this.nv.canvasPos2frac([x, y]);
    if (!frac || frac[0] < 0) return null;
    return rasToLps(this.nv.frac2mm(frac));
  }

  /** The view under a point of the page (client pixels), or null. */
  viewAt(clientX: number, clientY: number): ViewKind | null {
    for (const tile of this.tiles()) {
      const r = tile.rect;
      if (clientX >= r.left && clientX < r.left + r.width && clientY >= r.top && clientY < r.top + r.height) return tile.kind;
    }
    return null;
  }

  /** Each view's rectangle in client pixels (what a test clicks on or crops a screenshot to). */
  tiles(): Array<{ kind: ViewKind; rect: { left: number; top: number; width: number; height: number } }> {
    const box = this.canvas.getBoundingClientRect();
    const sx = box.width / this.canvas.width;
    const sy = box.height / this.canvas.height;
    const out: Array<{ kind: ViewKind; rect: { left: number; top: number; width: number; height: number } }> = [];
    for (const s of this.nv.screenSlices) {
      const kind = KIND_OF[s.axCorSag];
      if (!kind) continue;
      const [l, t, w, h] = s.leftTopWidthHeight;
      out.push({ kind, rect: { left: box.left + l * sx, top: box.top + t * sy, width: w * sx, height: h * sy } });
    }
    return out;
  }
}
