// SPDX-License-Identifier: BSD-3-Clause
// Unit tests of the page's pure parts, in Node (no browser): the Canvas 2D views' geometry (which
// way each view shows the patient, for CTs stored in any axis order and direction) and the NIfTI
// reader the page uses without WebGL. The TypeScript is bundled in memory by esbuild.
//   node tests/units.test.mjs
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { build } from 'esbuild';

const here = dirname(fileURLToPath(import.meta.url));
const bundled = await build({
  stdin: { contents: "export { SliceGeometry } from './slices'; export { parseNifti } from './nifti'; export { placeLabels } from './labels';", resolveDir: join(here, '..', 'src'), loader: 'ts' },
  bundle: true,
  format: 'esm',
  platform: 'neutral',
  write: false,
  logLevel: 'error',
});
const { SliceGeometry, parseNifti, placeLabels } = await import(`data:text/javascript;base64,${Buffer.from(bundled.outputFiles[0].text).toString('base64')}`);

const ctOf = (direction, dimensions = [6, 5, 4], spacing = [0.5, 0.7, 2], origin = [10, -20, 30]) => ({
  name: 'test', url: '', dimensions, spacing_mm: spacing, origin_lps_mm: origin, direction, window: { min: 0, max: 1 }, range: { min: 0, max: 1 },
});
const rotation = (axis, angle) => {
  const [c, s] = [Math.cos(angle), Math.sin(angle)];
  const r = [1, 0, 0, 0, 1, 0, 0, 0, 1];
  const [a, b] = [0, 1, 2].filter((i) => i !== axis);
  r[3 * a + a] = c;
  r[3 * a + b] = -s;
  r[3 * b + a] = s;
  r[3 * b + b] = c;
  return r;
};
// Row-major, columns = the voxel axes in LPS: as stored by scanners and by ITK's readers.
const DIRECTIONS = {
  identity: [1, 0, 0, 0, 1, 0, 0, 0, 1],
  'RAS-stored (i to the right, j anterior)': [-1, 0, 0, 0, -1, 0, 0, 0, 1],
  'slices bottom to top reversed': [1, 0, 0, 0, 1, 0, 0, 0, -1],
  'sagittal acquisition (i along P, j along S, k along L)': [0, 0, 1, 1, 0, 0, 0, 1, 0],
  'coronal acquisition (j along I)': [1, 0, 0, 0, 0, 1, 0, -1, 0],
  'oblique, 10 degrees about S': rotation(2, (10 * Math.PI) / 180),
};
// What each view shows to the screen's right (x) and down (y): a patient axis and sign (LPS).
const SCREEN = {
  axial: { x: [0, -1], y: [1, 1] }, // right: the patient's right; down: posterior
  coronal: { x: [0, -1], y: [2, -1] }, // down: inferior
  sagittal: { x: [1, -1], y: [2, -1] }, // right: anterior
};

for (const [name, direction] of Object.entries(DIRECTIONS)) {
  test(`each view shows the patient the same way up: ${name}`, () => {
    const g = new SliceGeometry(ctOf(direction));
    for (const [kind, screen] of Object.entries(SCREEN)) {
      const [w, h] = g.imageSize(kind);
      const at = (x, y) => g.lpsOf(g.ijkOnSlice(kind, x, y, 1));
      const right = at(w - 0.5, 0.5).map((v, i) => v - at(0.5, 0.5)[i]);
      const down = at(0.5, h - 0.5).map((v, i) => v - at(0.5, 0.5)[i]);
      const [ax, sx] = screen.x;
      const [ay, sy] = screen.y;
      // The named axis dominates each image direction, with the named sign.
      assert.ok(sx * right[ax] > 0.9 * Math.hypot(...right), `${kind}: image x runs along ${right.map((v) => v.toFixed(2))}`);
      assert.ok(sy * down[ay] > 0.9 * Math.hypot(...down), `${kind}: image y runs along ${down.map((v) => v.toFixed(2))}`);
    }
  });

  test(`image and voxel coordinates convert both ways: ${name}`, () => {
    const g = new SliceGeometry(ctOf(direction));
    for (const kind of Object.keys(SCREEN)) {
      const ijk = g.ijkOnSlice(kind, 2.25, 1.75, 2);
      const [x, y] = g.imageOf(kind, ijk);
      assert.ok(Math.abs(x - 2.25) < 1e-12 && Math.abs(y - 1.75) < 1e-12, `${kind}: (${x}, ${y})`);
      const p = g.lpsOf(ijk);
      assert.ok(g.ijkOf(p).every((v, i) => Math.abs(v - ijk[i]) < 1e-9), `${kind}: LPS and back`);
    }
  });

  test(`a slice's pixels are the voxels under them: ${name}`, () => {
    const ct = ctOf(direction);
    const g = new SliceGeometry(ct);
    const [nx, ny, nz] = ct.dimensions;
    const voxels = Float32Array.from({ length: nx * ny * nz }, (_, i) => i); // each voxel holds its own index
    for (const kind of Object.keys(SCREEN)) {
      const [w, h] = g.imageSize(kind);
      const { vn } = g.viewAxes(kind);
      const index = ct.dimensions[vn] - 2;
      const out = new Uint32Array(w * h);
      g.fillSlice(out, kind, index, voxels, null, 0, (v) => v);
      for (let y = 0; y < h; y++)
        for (let x = 0; x < w; x++) {
          const [i, j, k] = g.ijkOnSlice(kind, x + 0.5, y + 0.5, index).map((v) => Math.round(v));
          assert.equal(out[y * w + x], i + nx * (j + ny * k), `${kind} pixel (${x}, ${y})`);
        }
    }
  });
}

test('the table path gives the same pixels as the direct one', () => {
  const ct = ctOf(DIRECTIONS['RAS-stored (i to the right, j anterior)']);
  const g = new SliceGeometry(ct);
  const voxels = Int16Array.from({ length: 120 }, (_, i) => i * 37 - 2000);
  const lut = Uint32Array.from({ length: 65536 }, (_, i) => (i * 7) >>> 0);
  const [w, h] = g.imageSize('coronal');
  const [a, b] = [new Uint32Array(w * h), new Uint32Array(w * h)];
  g.fillSlice(a, 'coronal', 2, voxels, lut, 32768, () => 0);
  g.fillSlice(b, 'coronal', 2, voxels, null, 0, (v) => ((v + 32768) * 7) >>> 0);
  assert.deepEqual(a, b);
});

/** A NIfTI-1 file as the server writes it (int16, 352-byte header). */
function nifti({ dims = [3, 2, 2], datatype = 4, bits = 16, offset = 352, slope = 1, inter = 0, size = 348 } = {}) {
  const count = dims[0] * dims[1] * dims[2];
  const buffer = new ArrayBuffer(offset + count * (bits / 8));
  const v = new DataView(buffer);
  v.setInt32(0, size, true);
  [3, ...dims, 1, 1, 1, 1].forEach((d, i) => v.setInt16(40 + 2 * i, d, true));
  v.setInt16(70, datatype, true);
  v.setInt16(72, bits, true);
  v.setFloat32(108, offset, true);
  v.setFloat32(112, slope, true);
  v.setFloat32(116, inter, true);
  new Uint8Array(buffer, 344, 4).set([0x6e, 0x2b, 0x31, 0]);
  if (datatype === 4) for (let i = 0; i < count; i++) v.setInt16(offset + 2 * i, i * 100 - 300, true);
  return buffer;
}

test('reads the voxels and their scaling from a NIfTI-1 file', () => {
  const read = parseNifti(nifti({ slope: 2, inter: -1 }), ctOf(DIRECTIONS.identity, [3, 2, 2]));
  assert.ok(read.data instanceof Int16Array);
  assert.deepEqual(Array.from(read.data), [-300, -200, -100, 0, 100, 200, 300, 400, 500, 600, 700, 800]);
  assert.equal(read.slope, 2);
  assert.equal(read.intercept, -1);
});

test('refuses a file that is not what the session describes, saying why', () => {
  const ct = ctOf(DIRECTIONS.identity, [3, 2, 2]);
  assert.throws(() => parseNifti(new ArrayBuffer(100), ct), /100 bytes; a NIfTI-1 file has at least 352/);
  assert.throws(() => parseNifti(nifti({ size: 540 }), ct), /not a little-endian NIfTI-1 file \(header size 540/);
  assert.throws(() => parseNifti(nifti({ dims: [3, 2, 3] }), ct), /3 x 2 x 3 voxels; the session says 3 x 2 x 2/);
  assert.throws(() => parseNifti(nifti({ datatype: 1024, bits: 64 }), ct), /voxel type 1024 is not one this page reads/);
  assert.throws(() => parseNifti(nifti().slice(0, 360), ct), /12 voxels of 2 bytes from byte 352 do not fit its 360 bytes/);
});

// The plan's labels (F-6 and F-7 a few pixels apart, Path-1 over F-2): none prints over another
// label or over another marker; the selected one keeps its usual place; in a crowd the labels
// that do not fit are left out, never drawn on top.
test('labels of nearby markers do not overlap', () => {
  const width = (text) => 6 * text.length;
  const overlap = (a, b) => a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom;
  const check = (requests, placed) => {
    for (let i = 0; i < placed.length; i++) {
      for (let j = i + 1; j < placed.length; j++) assert.ok(!overlap(placed[i].box, placed[j].box), `${placed[i].text} over ${placed[j].text}`);
      requests.forEach((r, k) => {
        if (k === placed[i].request) return;
        const m = { left: r.x - r.radius, top: r.y - r.radius, right: r.x + r.radius, bottom: r.y + r.radius };
        assert.ok(!overlap(placed[i].box, m), `${placed[i].text} over the marker of ${r.text}`);
      });
    }
  };
  const pair = [
    { text: 'F-6', x: 100, y: 100, radius: 3, priority: 1 },
    { text: 'F-7', x: 106, y: 102, radius: 3, priority: 1 },
    { text: 'F-2', x: 200, y: 50, radius: 3, priority: 1 },
    { text: 'Path-1', x: 203, y: 49, radius: 3, priority: 1 },
  ];
  const placed = placeLabels(pair, width, 11, 3);
  assert.equal(placed.length, 4);
  check(pair, placed);
  // The selected point's label is placed first, at its usual place (right of and above it).
  const selected = [{ ...pair[0], priority: 1 }, { ...pair[1], priority: 3 }];
  const first = placeLabels(selected, width, 11, 3);
  const seven = first.find((p) => p.text === 'F-7');
  assert.equal(seven.x, 106 + 3 + 3);
  assert.equal(seven.y, 102 - 3 - 3);
  // Twelve markers on one spot: some labels are left out, the rest apart.
  const crowd = Array.from({ length: 12 }, (_, i) => ({ text: `F-${i + 1}`, x: 300 + (i % 2), y: 300, radius: 2, priority: 0 }));
  const few = placeLabels(crowd, width, 11, 3);
  assert.ok(few.length >= 4 && few.length < 12, `${few.length} of 12 placed`);
  for (let i = 0; i < few.length; i++) for (let j = i + 1; j < few.length; j++) assert.ok(!overlap(few[i].box, few[j].box));
});
