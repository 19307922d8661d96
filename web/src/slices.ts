// SPDX-License-Identifier: BSD-3-Clause
// The navigator's views drawn on the CPU with Canvas 2D: the three slices through the tip, resliced
// here from the CT's voxels, and a 3D view of those planes in space with the pointer and the plan.
// Where WebGL runs in software (SwiftShader, llvmpipe: a VM, a remote desktop, a machine without a
// GPU driver) NiiVue's shaders fill every pixel on the CPU and fall far below 30 fps; copying three
// voxel planes through a lookup table costs a few milliseconds. A GPU machine keeps NiiVue, which
// adds volume rendering and the CT's surface.
import type { CtDescription, Plan } from './protocol';
import type { Vec3 } from './geometry';
import { type LabelRequest, type PlacedLabel, placeLabels } from './labels';
import { PALETTE, css } from './palette';
import type { ViewKind } from './viewer';

type Voxels = ArrayLike<number>;
type SliceKind = Exclude<ViewKind, 'render'>;
export type Layout = 'multiplanar' | 'render' | 'axial';

/** A slice view: the patient axis it is perpendicular to, and which patient axes run to the
 * screen's right (u) and down (v), with their signs (LPS: 0 left, 1 posterior, 2 superior). The
 * same orientation as NiiVue's default, so both renderers show the same picture. */
interface SliceAxes {
  normal: number;
  u: number;
  uSign: number;
  v: number;
  vSign: number;
  edges: [string, string, string, string]; // the letters at the left, right, top, bottom edges
}
const SLICE_AXES: Record<SliceKind, SliceAxes> = {
  axial: { normal: 2, u: 0, uSign: -1, v: 1, vSign: 1, edges: ['L', 'R', 'A', 'P'] },
  coronal: { normal: 1, u: 0, uSign: -1, v: 2, vSign: -1, edges: ['L', 'R', 'S', 'I'] },
  sagittal: { normal: 0, u: 1, uSign: -1, v: 2, vSign: -1, edges: ['P', 'A', 'S', 'I'] },
};
const KINDS: SliceKind[] = ['axial', 'coronal', 'sagittal'];
const PLANE_COLOUR: Record<SliceKind, string> = { sagittal: css(PALETTE.sagittal), coronal: css(PALETTE.coronal), axial: css(PALETTE.axial) };
const FIDUCIAL = css(PALETTE.fiducial);
const TARGET = css(PALETTE.target);
const PATH = css(PALETTE.trajectory);
const POINTER = css(PALETTE.pointer);

interface Rect {
  left: number;
  top: number;
  width: number;
  height: number;
}

/** One slice as an image: W x H pixels, pixel (x, y) covering [x, x+1) x [y, y+1). */
interface SliceImage {
  kind: SliceKind;
  index: number; // along the voxel axis perpendicular to the view
  width: number;
  height: number;
  canvas: HTMLCanvasElement;
  pixels: ImageData;
  key: string; // what it was drawn from (index and window), to redraw only on a change
}

/** Where a tile shows its slice: screen = origin + image coordinates times the scale. */
interface Placement {
  x0: number;
  y0: number;
  sx: number;
  sy: number;
}

export interface Scene {
  /** The tip and the pointer's direction (LPS), or null when the pointer cannot be shown as current. */
  tip: Vec3 | null;
  pointing: Vec3 | null;
  plan: Plan;
  selected: string;
  window: { min: number; max: number };
}

/** The voxel axis that runs closest to each patient axis, and whether it runs along it or against. */
function axisMap(direction: number[]): { voxelAxis: number[]; sign: number[] } {
  const voxelAxis = [-1, -1, -1];
  const sign = [1, 1, 1];
  const usedVoxel = [false, false, false];
  // Greedy on the largest remaining |D(r, c)|: a permutation even for an oblique CT.
  for (let n = 0; n < 3; n++) {
    let best = -1;
    let br = 0;
    let bc = 0;
    for (let r = 0; r < 3; r++) {
      if (voxelAxis[r] >= 0) continue;
      for (let c = 0; c < 3; c++) {
        if (usedVoxel[c]) continue;
        const m = Math.abs(direction[3 * r + c]);
        if (m > best) [best, br, bc] = [m, r, c];
      }
    }
    voxelAxis[br] = bc;
    usedVoxel[bc] = true;
    sign[br] = direction[3 * br + bc] < 0 ? -1 : 1;
  }
  return { voxelAxis, sign };
}

/** The views' geometry on the CT's voxel grid, without drawing: which voxel axes each view shows
 * and which way, between patient LPS, voxel coordinates and a view's image coordinates. */
export class SliceGeometry {
  readonly ct: CtDescription;
  protected readonly voxelAxis: number[];
  protected readonly axisSign: number[];
  protected readonly strides: number[];

  constructor(ct: CtDescription) {
    this.ct = ct;
    ({ voxelAxis: this.voxelAxis, sign: this.axisSign } = axisMap(ct.direction));
    this.strides = [1, ct.dimensions[0], ct.dimensions[0] * ct.dimensions[1]];
  }

  /** Continuous voxel coordinates of a patient point (LPS mm). */
  ijkOf(p: Vec3): Vec3 {
    const { origin_lps_mm: o, spacing_mm: s, direction: d } = this.ct;
    const r = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    return [0, 1, 2].map((c) => (d[c] * r[0] + d[3 + c] * r[1] + d[6 + c] * r[2]) / s[c]) as Vec3;
  }

  lpsOf(ijk: Vec3): Vec3 {
    const { origin_lps_mm: o, spacing_mm: s, direction: d } = this.ct;
    return [0, 1, 2].map((r) => o[r] + d[3 * r] * ijk[0] * s[0] + d[3 * r + 1] * ijk[1] * s[1] + d[3 * r + 2] * ijk[2] * s[2]) as Vec3;
  }

  /** The voxel axes of a view: along its image's x and y, and across it; and whether x or y runs
   * against the voxel index. */
  viewAxes(kind: SliceKind) {
    const a = SLICE_AXES[kind];
    const vu = this.voxelAxis[a.u];
    const vv = this.voxelAxis[a.v];
    const vn = this.voxelAxis[a.normal];
    return { vu, vv, vn, flipU: a.uSign * this.axisSign[a.u] < 0, flipV: a.vSign * this.axisSign[a.v] < 0 };
  }

  /** A view's image size in pixels (one per voxel). */
  imageSize(kind: SliceKind): [number, number] {
    const { vu, vv } = this.viewAxes(kind);
    return [this.ct.dimensions[vu], this.ct.dimensions[vv]];
  }

  /** Image coordinates (x, y) of continuous voxel coordinates on a view. */
  imageOf(kind: SliceKind, ijk: Vec3): [number, number] {
    const { vu, vv, flipU, flipV } = this.viewAxes(kind);
    const w = this.ct.dimensions[vu];
    const h = this.ct.dimensions[vv];
    return [(flipU ? w - 1 - ijk[vu] : ijk[vu]) + 0.5, (flipV ? h - 1 - ijk[vv] : ijk[vv]) + 0.5];
  }

  /** Continuous voxel coordinates of an image point on a view's slice. */
  ijkOnSlice(kind: SliceKind, x: number, y: number, index: number): Vec3 {
    const { vu, vv, vn, flipU, flipV } = this.viewAxes(kind);
    const w = this.ct.dimensions[vu];
    const h = this.ct.dimensions[vv];
    const ijk: Vec3 = [0, 0, 0];
    ijk[vu] = flipU ? w - 1 - (x - 0.5) : x - 0.5;
    ijk[vv] = flipV ? h - 1 - (y - 0.5) : y - 0.5;
    ijk[vn] = index;
    return ijk;
  }

  /** Writes a slice's pixels (one RGBA word each, row by row) from the voxels (x fastest in the
   * file): through the table where there is one (indexed by stored value plus offset), else
   * through grey(). */
  fillSlice(out: Uint32Array, kind: SliceKind, index: number, voxels: Voxels, lut: Uint32Array | null, offset: number, grey: (value: number) => number): void {
    const { vu, vv, vn, flipU, flipV } = this.viewAxes(kind);
    const [width, height] = this.imageSize(kind);
    const su = this.strides[vu];
    const stepU = flipU ? -su : su;
    for (let y = 0; y < height; y++) {
      const iv = flipV ? height - 1 - y : y;
      let at = index * this.strides[vn] + iv * this.strides[vv] + (flipU ? (width - 1) * su : 0);
      const row = y * width;
      if (lut) {
        for (let x = 0; x < width; x++, at += stepU) out[row + x] = lut[voxels[at] + offset];
      } else {
        for (let x = 0; x < width; x++, at += stepU) out[row + x] = grey(voxels[at]);
      }
    }
  }
}

export class CanvasViews extends SliceGeometry {
  readonly canvas: HTMLCanvasElement;
  layout: Layout = 'multiplanar';
  show3d = true;
  drawingScale = 1;
  /** The 3D view's camera: turned about the patient's S axis, and raised above the axial plane. */
  azimuth = 0.6;
  elevation = 0.35;
  /** The plan's labels as last drawn in each slice view, and how many were asked for (tests read it). */
  readonly lastLabels: Partial<Record<string, { placed: PlacedLabel[]; requested: number }>> = {};
  private readonly voxels: Voxels;
  private readonly slope: number;
  private readonly intercept: number;
  private readonly images = new Map<SliceKind, SliceImage>();
  private lut: Uint32Array | null = null;
  private lutKey = '';
  private lutOffset = 0;
  private lastIjk: Vec3;
  private onChange: () => void;

  constructor(canvas: HTMLCanvasElement, ct: CtDescription, voxels: Voxels, scaling: { slope: number; intercept: number }, onChange: () => void) {
    const expected = ct.dimensions[0] * ct.dimensions[1] * ct.dimensions[2];
    if (voxels.length < expected) throw new Error(`the CT holds ${voxels.length} voxels; its ${ct.dimensions.join(' x ')} grid needs ${expected}`);
    super(ct);
    this.canvas = canvas;
    this.voxels = voxels;
    this.slope = Number.isFinite(scaling.slope) && scaling.slope !== 0 ? scaling.slope : 1;
    this.intercept = Number.isFinite(scaling.intercept) ? scaling.intercept : 0;
    this.lastIjk = ct.dimensions.map((d) => Math.floor(d / 2)) as Vec3;
    this.onChange = onChange;
    this.listen();
  }

  static readonly LAYOUTS: Layout[] = ['multiplanar', 'render', 'axial'];
  nextLayout(): void {
    this.layout = CanvasViews.LAYOUTS[(CanvasViews.LAYOUTS.indexOf(this.layout) + 1) % CanvasViews.LAYOUTS.length];
  }

  /** The window as a table from stored value to grey, for 8- and 16-bit voxels. */
  private lookup(levels: { min: number; max: number }): Uint32Array | null {
    const key = `${levels.min}|${levels.max}`;
    if (this.lut && this.lutKey === key) return this.lut;
    const v = this.voxels;
    let size = 0;
    let offset = 0;
    if (v instanceof Int16Array) [size, offset] = [65536, 32768];
    else if (v instanceof Uint16Array) [size, offset] = [65536, 0];
    else if (v instanceof Uint8Array) [size, offset] = [256, 0];
    else if (v instanceof Int8Array) [size, offset] = [256, 128];
    else return null;
    const lut = this.lut && this.lut.length === size ? this.lut : new Uint32Array(size);
    const span = levels.max - levels.min;
    for (let i = 0; i < size; i++) lut[i] = this.grey(((i - offset) * this.slope + this.intercept - levels.min) / span);
    this.lut = lut;
    this.lutKey = key;
    this.lutOffset = offset;
    return lut;
  }

  private grey(fraction: number): number {
    const g = Math.round(255 * Math.min(1, Math.max(0, fraction)));
    return (0xff000000 | (g << 16) | (g << 8) | g) >>> 0; // RGBA bytes, little-endian
  }

  /** The slice of that kind at that index, redrawn only when the index or the window changed. */
  private slice(kind: SliceKind, index: number, levels: { min: number; max: number }): SliceImage {
    const key = `${index}|${levels.min}|${levels.max}`;
    const old = this.images.get(kind);
    if (old && old.key === key) return old;
    const [width, height] = this.imageSize(kind);
    const canvas = old?.canvas ?? document.createElement('canvas');
    if (canvas.width !== width || canvas.height !== height) [canvas.width, canvas.height] = [width, height];
    // On the CPU (willReadFrequently): drawn from here, and so never a round trip through WebGL.
    const context = canvas.getContext('2d', { willReadFrequently: true })!;
    const image = old?.pixels ?? context.createImageData(width, height);
    const lut = this.lookup(levels);
    const span = levels.max - levels.min;
    this.fillSlice(new Uint32Array(image.data.buffer), kind, index, this.voxels, lut, this.lutOffset,
                   (v) => this.grey((v * this.slope + this.intercept - levels.min) / span));
    context.putImageData(image, 0, 0);
    const made: SliceImage = { kind, index, width, height, canvas, pixels: image, key };
    this.images.set(kind, made);
    return made;
  }

  /** The tiles of the layout, in canvas pixels. */
  private layoutTiles(): Array<{ kind: ViewKind; rect: Rect }> {
    const w = this.canvas.width;
    const h = this.canvas.height;
    if (this.layout === 'render') return [{ kind: 'render', rect: { left: 0, top: 0, width: w, height: h } }];
    if (this.layout === 'axial') return [{ kind: 'axial', rect: { left: 0, top: 0, width: w, height: h } }];
    const hw = Math.floor(w / 2);
    const hh = Math.floor(h / 2);
    // NiiVue's grid, so that changing the renderer keeps each view in its place.
    const tiles: Array<{ kind: ViewKind; rect: Rect }> = [
      { kind: 'coronal', rect: { left: 0, top: 0, width: hw, height: hh } },
      { kind: 'sagittal', rect: { left: hw, top: 0, width: w - hw, height: hh } },
      { kind: 'axial', rect: { left: 0, top: hh, width: hw, height: h - hh } },
    ];
    if (this.show3d) tiles.push({ kind: 'render', rect: { left: hw, top: hh, width: w - hw, height: h - hh } });
    return tiles;
  }

  /** Each view's rectangle in client pixels (what a test crops a screenshot to). */
  tiles(): Array<{ kind: ViewKind; rect: Rect }> {
    const box = this.canvas.getBoundingClientRect();
    const sx = box.width / this.canvas.width;
    const sy = box.height / this.canvas.height;
    return this.layoutTiles().map((t) => ({
      kind: t.kind,
      rect: { left: box.left + t.rect.left * sx, top: box.top + t.rect.top * sy, width: t.rect.width * sx, height: t.rect.height * sy },
    }));
  }

  /** Matches the canvas to its size on the page at the drawing scale. */
  private fit(): void {
    const ratio = window.devicePixelRatio * this.drawingScale;
    const w = Math.max(1, Math.round(this.canvas.clientWidth * ratio));
    const h = Math.max(1, Math.round(this.canvas.clientHeight * ratio));
    if (this.canvas.width !== w || this.canvas.height !== h) [this.canvas.width, this.canvas.height] = [w, h];
  }

  /** Draws the scene; returns the voxel indices (i, j, k) of the slices shown. */
  draw(scene: Scene): Vec3 {
    this.fit();
    if (scene.tip) {
      const ijk = this.ijkOf(scene.tip);
      this.lastIjk = ijk.map((v, c) => Math.min(this.ct.dimensions[c] - 1, Math.max(0, Math.round(v)))) as Vec3;
    }
    const levels = scene.window.max > scene.window.min ? scene.window : { min: scene.window.min, max: scene.window.min + 1 };
    const images = new Map<SliceKind, SliceImage>();
    for (const kind of KINDS) images.set(kind, this.slice(kind, this.lastIjk[this.viewAxes(kind).vn], levels));
    // A CPU canvas: with software WebGL, a canvas drawn by the GPU path is several times slower.
    const g = this.canvas.getContext('2d', { alpha: false, willReadFrequently: true })!;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.fillStyle = 'rgb(13,15,18)';
    g.fillRect(0, 0, this.canvas.width, this.canvas.height);
    const pixel = Math.max(1, this.canvas.width / 1000);
    for (const tile of this.layoutTiles()) {
      g.save();
      g.beginPath();
      g.rect(tile.rect.left, tile.rect.top, tile.rect.width, tile.rect.height);
      g.clip();
      if (tile.kind === 'render') this.draw3d(g, tile.rect, images, scene, pixel);
      else this.draw2d(g, tile.rect, images.get(tile.kind)!, scene, pixel);
      g.restore();
      g.strokeStyle = 'rgb(40,45,52)';
      g.lineWidth = pixel;
      g.strokeRect(tile.rect.left, tile.rect.top, tile.rect.width, tile.rect.height);
    }
    return [...this.lastIjk] as Vec3;
  }

  private draw2d(g: CanvasRenderingContext2D, rect: Rect, image: SliceImage, scene: Scene, pixel: number): void {
    const { vu, vv } = this.viewAxes(image.kind);
    const s = this.ct.spacing_mm;
    const mmW = image.width * s[vu];
    const mmH = image.height * s[vv];
    const zoom = Math.min(rect.width / mmW, rect.height / mmH) * 0.96;
    const at: Placement = {
      x0: rect.left + (rect.width - mmW * zoom) / 2,
      y0: rect.top + (rect.height - mmH * zoom) / 2,
      sx: s[vu] * zoom,
      sy: s[vv] * zoom,
    };
    g.imageSmoothingEnabled = true;
    g.globalAlpha = scene.tip ? 1 : 0.45; // no current pointer: the CT dims, under the red banner
    g.drawImage(image.canvas, at.x0, at.y0, image.width * at.sx, image.height * at.sy);
    g.globalAlpha = 1;
    const screen = (p: Vec3): [number, number] => {
      const [x, y] = this.imageOf(image.kind, this.ijkOf(p));
      return [at.x0 + x * at.sx, at.y0 + y * at.sy];
    };
    const mm = zoom; // screen pixels per mm
    // The plan, projected onto the slice: full where it lies within 3 mm of it, faint beyond.
    const normal = SLICE_AXES[image.kind].normal;
    const slicePlane = this.lpsOf(this.ijkOnSlice(image.kind, 0.5, 0.5, image.index))[normal];
    const near = (p: Vec3) => Math.abs(p[normal] - slicePlane) <= 3;
    g.font = `${Math.round(11 * pixel)}px system-ui, sans-serif`;
    // Markers first; their labels after, placed so that none prints over another or over a marker.
    const requests: LabelRequest[] = [];
    const alphas: number[] = [];
    const marker = (p: Vec3, radius: number, colour: string, label: string, selected: boolean) => {
      const [x, y] = screen(p);
      const close = near(p);
      g.globalAlpha = close ? 1 : 0.35;
      g.beginPath();
      const r = Math.max(2 * pixel, radius * mm);
      g.arc(x, y, r, 0, 2 * Math.PI);
      g.fillStyle = colour;
      g.fill();
      if (selected) {
        g.lineWidth = 1.5 * pixel;
        g.strokeStyle = 'white';
        g.beginPath();
        g.arc(x, y, Math.max(5 * pixel, radius * mm + 4 * pixel), 0, 2 * Math.PI);
        g.stroke();
      }
      requests.push({ text: label, x, y, radius: selected ? Math.max(5 * pixel, radius * mm + 4 * pixel) : r, priority: (selected ? 2 : 0) + (close ? 1 : 0) });
      alphas.push(close ? 1 : 0.35);
      g.globalAlpha = 1;
    };
    for (const f of scene.plan.fiducials) marker(f.p_lps_mm, 1.5, FIDUCIAL, f.label, false);
    for (const t of scene.plan.trajectories) {
      const [ex, ey] = screen(t.entry_lps_mm);
      const [tx, ty] = screen(t.target_lps_mm);
      g.globalAlpha = near(t.target_lps_mm) || near(t.entry_lps_mm) ? 1 : 0.35;
      g.strokeStyle = PATH;
      g.lineWidth = Math.max(pixel, 1.2 * mm);
      g.beginPath();
      g.moveTo(ex, ey);
      g.lineTo(tx, ty);
      g.stroke();
      marker(t.target_lps_mm, 1.6, PATH, t.label, t.label === scene.selected);
    }
    for (const t of scene.plan.targets) marker(t.p_lps_mm, 2.0, TARGET, t.label, t.label === scene.selected);
    const colours = [...scene.plan.fiducials.map(() => FIDUCIAL), ...scene.plan.trajectories.map(() => PATH), ...scene.plan.targets.map(() => TARGET)];
    const labels = placeLabels(requests, (text) => g.measureText(text).width, 11 * pixel, 3 * pixel);
    for (const l of labels) {
      g.globalAlpha = alphas[l.request];
      g.fillStyle = colours[l.request];
      g.fillText(l.text, l.x, l.y);
    }
    g.globalAlpha = 1;
    this.lastLabels[image.kind] = { placed: labels, requested: requests.length };
    // The crosshair and the pointer: only for a pose that is current.
    if (scene.tip && scene.pointing) {
      const [cx, cy] = screen(scene.tip);
      const left = at.x0;
      const right = at.x0 + image.width * at.sx;
      const top = at.y0;
      const bottom = at.y0 + image.height * at.sy;
      g.strokeStyle = 'rgba(255,217,26,0.75)';
      g.lineWidth = pixel;
      g.beginPath();
      g.moveTo(left, cy);
      g.lineTo(cx - 8 * pixel, cy);
      g.moveTo(cx + 8 * pixel, cy);
      g.lineTo(right, cy);
      g.moveTo(cx, top);
      g.lineTo(cx, cy - 8 * pixel);
      g.moveTo(cx, cy + 8 * pixel);
      g.lineTo(cx, bottom);
      g.stroke();
      this.drawPointer(g, screen, scene.tip, scene.pointing, mm, pixel);
    }
    // The orientation at the edges, and which slice this is.
    g.fillStyle = 'rgba(230,230,230,0.8)';
    const [l, r, t, b] = SLICE_AXES[image.kind].edges;
    const pad = 6 * pixel;
    g.textBaseline = 'middle';
    g.textAlign = 'left';
    g.fillText(l, rect.left + pad, rect.top + rect.height / 2);
    g.textAlign = 'right';
    g.fillText(r, rect.left + rect.width - pad, rect.top + rect.height / 2);
    g.textAlign = 'center';
    g.fillText(t, rect.left + rect.width / 2, rect.top + pad + 4 * pixel);
    g.fillText(b, rect.left + rect.width / 2, rect.top + rect.height - pad - 4 * pixel);
    g.textAlign = 'left';
    g.fillStyle = PLANE_COLOUR[image.kind];
    g.fillText(`${image.kind} ${image.index + 1}/${this.ct.dimensions[this.viewAxes(image.kind).vn]}`, rect.left + pad, rect.top + rect.height - pad - 4 * pixel);
    g.textBaseline = 'alphabetic';
  }

  /** The pointer as its shaft and tip cone, through any projection to screen pixels. */
  private drawPointer(g: CanvasRenderingContext2D, screen: (p: Vec3) => [number, number], tip: Vec3, pointing: Vec3, mm: number, pixel: number): void {
    const along = (d: number): Vec3 => [tip[0] - d * pointing[0], tip[1] - d * pointing[1], tip[2] - d * pointing[2]];
    const [tx, ty] = screen(tip);
    const [bx, by] = screen(along(12));
    const [hx, hy] = screen(along(140));
    g.lineCap = 'round';
    g.strokeStyle = 'rgba(0,0,0,0.6)';
    g.lineWidth = Math.max(3 * pixel, 3.2 * mm + 2 * pixel);
    g.beginPath();
    g.moveTo(bx, by);
    g.lineTo(hx, hy);
    g.stroke();
    g.strokeStyle = POINTER;
    g.lineWidth = Math.max(2 * pixel, 3.2 * mm);
    g.stroke();
    g.lineWidth = Math.max(1.5 * pixel, 1.6 * mm);
    g.beginPath();
    g.moveTo(tx, ty);
    g.lineTo(bx, by);
    g.stroke();
    g.fillStyle = POINTER;
    g.beginPath();
    g.arc(tx, ty, 2.5 * pixel, 0, 2 * Math.PI);
    g.fill();
    g.lineCap = 'butt';
  }

  /** The 3D view: the three slices as planes in space, each cut in four at the tip and painted far
   * to near, with the CT's box, the plan and the pointer over them. */
  private draw3d(g: CanvasRenderingContext2D, rect: Rect, images: Map<SliceKind, SliceImage>, scene: Scene, pixel: number): void {
    const dims = this.ct.dimensions;
    const corners: Vec3[] = [];
    for (let c = 0; c < 8; c++) corners.push(this.lpsOf([0, 1, 2].map((a) => ((c >> a) & 1 ? dims[a] - 0.5 : -0.5)) as Vec3));
    const centre = [0, 1, 2].map((a) => corners.reduce((sum, p) => sum + p[a], 0) / 8) as Vec3;
    const diagonal = Math.hypot(...[0, 1, 2].map((a) => corners[7][a] - corners[0][a]));
    const ca = Math.cos(this.azimuth);
    const sa = Math.sin(this.azimuth);
    const ce = Math.cos(this.elevation);
    const se = Math.sin(this.elevation);
    // Towards the viewer, right and up, in LPS: at azimuth 0 the viewer stands anterior.
    const f: Vec3 = [ce * sa, -ce * ca, se];
    const right: Vec3 = [ca, sa, 0];
    const up: Vec3 = [f[1] * right[2] - f[2] * right[1], f[2] * right[0] - f[0] * right[2], f[0] * right[1] - f[1] * right[0]];
    const zoom = (Math.min(rect.width, rect.height) * 0.95) / diagonal;
    const cx = rect.left + rect.width / 2;
    const cy = rect.top + rect.height / 2;
    const screen = (p: Vec3): [number, number] => {
      const d = [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]];
      return [cx + zoom * (d[0] * right[0] + d[1] * right[1] + d[2] * right[2]), cy - zoom * (d[0] * up[0] + d[1] * up[1] + d[2] * up[2])];
    };
    const depth = (p: Vec3) => (p[0] - centre[0]) * f[0] + (p[1] - centre[1]) * f[1] + (p[2] - centre[2]) * f[2];

    // The box, behind everything.
    g.strokeStyle = 'rgba(150,160,170,0.5)';
    g.lineWidth = pixel;
    g.beginPath();
    for (let c = 0; c < 8; c++)
      for (let a = 0; a < 3; a++) {
        if ((c >> a) & 1) continue;
        const [x0, y0] = screen(corners[c]);
        const [x1, y1] = screen(corners[c | (1 << a)]);
        g.moveTo(x0, y0);
        g.lineTo(x1, y1);
      }
    g.stroke();

    // The planes' quarters, far to near.
    const quarters: Array<{ depth: number; draw: () => void }> = [];
    for (const kind of KINDS) {
      const image = images.get(kind)!;
      const [tx, ty] = this.imageOf(kind, this.lastIjk);
      const xs = [0, Math.min(image.width, Math.max(0, tx)), image.width];
      const ys = [0, Math.min(image.height, Math.max(0, ty)), image.height];
      for (let qx = 0; qx < 2; qx++)
        for (let qy = 0; qy < 2; qy++) {
          const [x0, x1, y0, y1] = [xs[qx], xs[qx + 1], ys[qy], ys[qy + 1]];
          if (x1 - x0 < 1e-6 || y1 - y0 < 1e-6) continue;
          const p00 = this.lpsOf(this.ijkOnSlice(kind, x0, y0, image.index));
          const p10 = this.lpsOf(this.ijkOnSlice(kind, x1, y0, image.index));
          const p01 = this.lpsOf(this.ijkOnSlice(kind, x0, y1, image.index));
          const mid = this.lpsOf(this.ijkOnSlice(kind, (x0 + x1) / 2, (y0 + y1) / 2, image.index));
          quarters.push({
            depth: depth(mid),
            draw: () => {
              const [ax, ay] = screen(p00);
              const [bx, by] = screen(p10);
              const [dx, dy] = screen(p01);
              const a = (bx - ax) / (x1 - x0);
              const b = (by - ay) / (x1 - x0);
              const c = (dx - ax) / (y1 - y0);
              const d = (dy - ay) / (y1 - y0);
              g.save();
              g.setTransform(a, b, c, d, ax - a * x0 - c * y0, ay - b * x0 - d * y0);
              g.drawImage(image.canvas, x0, y0, x1 - x0, y1 - y0, x0, y0, x1 - x0, y1 - y0);
              g.restore();
            },
          });
        }
    }
    g.globalAlpha = scene.tip ? 1 : 0.45;
    quarters.sort((p, q) => p.depth - q.depth);
    for (const q of quarters) q.draw();
    g.globalAlpha = 1;

    // Each plane's frame in its colour, while the pointer is current (they cross at its tip).
    if (scene.tip && scene.pointing) {
      g.lineWidth = 1.5 * pixel;
      for (const kind of KINDS) {
        const image = images.get(kind)!;
        const ring = [
          [0, 0],
          [image.width, 0],
          [image.width, image.height],
          [0, image.height],
        ].map(([x, y]) => screen(this.lpsOf(this.ijkOnSlice(kind, x, y, image.index))));
        g.strokeStyle = PLANE_COLOUR[kind];
        g.beginPath();
        ring.forEach(([x, y], i) => (i ? g.lineTo(x, y) : g.moveTo(x, y)));
        g.closePath();
        g.stroke();
      }
    }
    // The plan and the pointer, over the planes (a tool hidden behind a slice is still shown).
    const dot = (p: Vec3, radius: number, colour: string) => {
      const [x, y] = screen(p);
      g.fillStyle = colour;
      g.beginPath();
      g.arc(x, y, Math.max(2 * pixel, radius * zoom), 0, 2 * Math.PI);
      g.fill();
    };
    for (const f of scene.plan.fiducials) dot(f.p_lps_mm, 1.5, FIDUCIAL);
    g.strokeStyle = PATH;
    g.lineWidth = Math.max(pixel, 1.2 * zoom);
    for (const t of scene.plan.trajectories) {
      const [ex, ey] = screen(t.entry_lps_mm);
      const [tx, ty] = screen(t.target_lps_mm);
      g.beginPath();
      g.moveTo(ex, ey);
      g.lineTo(tx, ty);
      g.stroke();
      dot(t.target_lps_mm, 1.6, PATH);
    }
    for (const t of scene.plan.targets) dot(t.p_lps_mm, 2.0, TARGET);
    if (scene.tip && scene.pointing) this.drawPointer(g, screen, scene.tip, scene.pointing, zoom, pixel);
    g.fillStyle = 'rgba(230,230,230,0.8)';
    g.font = `${Math.round(11 * pixel)}px system-ui, sans-serif`;
    g.fillText('3D: drag to turn', rect.left + 6 * pixel, rect.top + rect.height - 8 * pixel);
  }

  /** Dragging in the 3D view turns it; a right-button drag on a slice sets the window (sideways
   * its width, up and down its level), as NiiVue does. */
  private listen(): void {
    let drag: { x: number; y: number; kind: ViewKind; button: number } | null = null;
    this.canvas.addEventListener('contextmenu', (e) => e.preventDefault());
    // A resized page redraws at its new size even while no state comes (tracker stopped).
    new ResizeObserver(() => this.onChange()).observe(this.canvas);
    this.canvas.addEventListener('pointerdown', (e) => {
      const kind = this.viewAt(e.clientX, e.clientY);
      if (!kind) return;
      drag = { x: e.clientX, y: e.clientY, kind, button: e.button };
      this.canvas.setPointerCapture(e.pointerId);
    });
    this.canvas.addEventListener('pointerup', () => {
      drag = null;
    });
    this.canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x;
      const dy = e.clientY - drag.y;
      [drag.x, drag.y] = [e.clientX, e.clientY];
      if (drag.kind === 'render' && drag.button === 0) {
        this.azimuth -= dx * 0.01;
        this.elevation = Math.max(-1.5, Math.min(1.5, this.elevation + dy * 0.01));
        this.onChange();
      } else if (drag.kind !== 'render' && drag.button === 2) {
        this.onWindowDrag?.(dx, dy);
      }
    });
  }

  /** Called with a right-button drag's movement on a slice (client pixels). */
  onWindowDrag: ((dx: number, dy: number) => void) | null = null;

  /** The view under a point of the page (client pixels), or null. */
  viewAt(clientX: number, clientY: number): ViewKind | null {
    for (const tile of this.tiles()) {
      const r = tile.rect;
      if (clientX >= r.left && clientX < r.left + r.width && clientY >= r.top && clientY < r.top + r.height) return tile.kind;
    }
    return null;
  }
}

/** Whether this browser's WebGL draws on the CPU (and so the Canvas 2D views keep up better). */
export function softwareWebgl(gl: WebGL2RenderingContext | WebGLRenderingContext | null): { software: boolean; renderer: string } {
  if (!gl) return { software: true, renderer: 'no WebGL' };
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const renderer = String(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
  return { software: /swiftshader|llvmpipe|softpipe|software|basic render/i.test(renderer), renderer };
}
