// SPDX-License-Identifier: BSD-3-Clause
// The server's volume (a NIfTI-1 file, /api/volume.nii) read without NiiVue, for a browser that
// has no WebGL: the Canvas 2D views need only its voxels and their scaling.
import type { CtDescription } from './protocol';

export interface Voxels {
  data: Int16Array | Uint16Array | Uint8Array | Int8Array | Int32Array | Uint32Array | Float32Array;
  slope: number;
  intercept: number;
}

const TYPES: Record<number, { bytes: number; make: (b: ArrayBuffer, at: number, n: number) => Voxels['data'] }> = {
  2: { bytes: 1, make: (b, at, n) => new Uint8Array(b, at, n) },
  4: { bytes: 2, make: (b, at, n) => new Int16Array(b, at, n) },
  8: { bytes: 4, make: (b, at, n) => new Int32Array(b, at, n) },
  16: { bytes: 4, make: (b, at, n) => new Float32Array(b, at, n) },
  256: { bytes: 1, make: (b, at, n) => new Int8Array(b, at, n) },
  512: { bytes: 2, make: (b, at, n) => new Uint16Array(b, at, n) },
  768: { bytes: 4, make: (b, at, n) => new Uint32Array(b, at, n) },
};

/** Parses a little-endian, uncompressed single-file NIfTI-1 volume, checked against the grid the
 * session describes. */
export function parseNifti(buffer: ArrayBuffer, ct: CtDescription): Voxels {
  if (buffer.byteLength < 352) throw new Error(`the volume holds ${buffer.byteLength} bytes; a NIfTI-1 file has at least 352`);
  const view = new DataView(buffer);
  if (view.getInt32(0, true) !== 348) throw new Error(`the volume is not a little-endian NIfTI-1 file (header size ${view.getInt32(0, true)}, expected 348)`);
  const dims = [1, 2, 3].map((i) => view.getInt16(40 + 2 * i, true));
  if (dims.some((d, i) => d !== ct.dimensions[i])) throw new Error(`the volume is ${dims.join(' x ')} voxels; the session says ${ct.dimensions.join(' x ')}`);
  const code = view.getInt16(70, true);
  const type = TYPES[code];
  if (!type) throw new Error(`the volume's voxel type ${code} is not one this page reads (${Object.keys(TYPES).join(', ')})`);
  const offset = Math.round(view.getFloat32(108, true));
  const count = dims[0] * dims[1] * dims[2];
  if (offset < 352 || offset % type.bytes !== 0 || offset + count * type.bytes > buffer.byteLength)
    throw new Error(`the volume's ${count} voxels of ${type.bytes} bytes from byte ${offset} do not fit its ${buffer.byteLength} bytes`);
  return { data: type.make(buffer, offset, count), slope: view.getFloat32(112, true), intercept: view.getFloat32(116, true) };
}

export async function loadNifti(ct: CtDescription): Promise<Voxels> {
  const response = await fetch(ct.url, { cache: 'no-store' });
  if (!response.ok) throw new Error(`${ct.url}: HTTP ${response.status}`);
  return parseNifti(await response.arrayBuffer(), ct);
}
