// SPDX-License-Identifier: BSD-3-Clause
// Coordinates and the small meshes the viewer draws. ignav speaks patient LPS (as DICOM and the
// server do); NIfTI, and so NiiVue's world, is RAS. The conversion lives here and only here.

export type Vec3 = [number, number, number];

/** Patient LPS millimetres to NiiVue's RAS world (the same point). */
export function lpsToRas(p: Vec3): Vec3 {
  return [-p[0], -p[1], p[2]];
}
/** NiiVue's RAS world to patient LPS. */
/** Points packed x, y, z (LPS) converted to RAS in place. */
export function lpsArrayToRas(xyz: Float32Array): Float32Array {
  for (let i = 0; i + 2 < xyz.length; i += 3) {
    xyz[i] = -xyz[i];
    xyz[i + 1] = -xyz[i + 1];
  }
  return xyz;
}

export function rasToLps(p: ArrayLike<number>): Vec3 {
  return [-p[0], -p[1], p[2]];
}

export const sub = (a: Vec3, b: Vec3): Vec3 => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const add = (a: Vec3, b: Vec3): Vec3 => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
export const scale = (a: Vec3, s: number): Vec3 => [a[0] * s, a[1] * s, a[2] * s];
export const dot = (a: Vec3, b: Vec3): number => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const cross = (a: Vec3, b: Vec3): Vec3 => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const norm = (a: Vec3): number => Math.hypot(a[0], a[1], a[2]);
export const normalize = (a: Vec3): Vec3 => {
  const n = norm(a);
  return n > 0 ? scale(a, 1 / n) : [0, 0, 1];
};

/** Triangles gathered for one NiiVue mesh: vertex positions (RAS mm) and indices. */
export class MeshBuilder {
  pts: number[] = [];
  tris: number[] = [];

  get vertexCount(): number {
    return this.pts.length / 3;
  }

  /** A UV sphere. */
  sphere(center: Vec3, radius: number, rings = 8, sectors = 12): this {
    const base = this.vertexCount;
    for (let r = 0; r <= rings; r++) {
      const theta = (Math.PI * r) / rings;
      for (let s = 0; s < sectors; s++) {
        const phi = (2 * Math.PI * s) / sectors;
        this.pts.push(
          center[0] + radius * Math.sin(theta) * Math.cos(phi),
          center[1] + radius * Math.sin(theta) * Math.sin(phi),
          center[2] + radius * Math.cos(theta),
        );
      }
    }
    for (let r = 0; r < rings; r++) {
      for (let s = 0; s < sectors; s++) {
        const a = base + r * sectors + s;
        const b = base + r * sectors + ((s + 1) % sectors);
        const c = a + sectors;
        const d = b + sectors;
        this.tris.push(a, c, b, b, c, d);
      }
    }
    return this;
  }

  /** A cone or cylinder from `a` (radius ra) to `b` (radius rb), capped. */
  frustum(a: Vec3, b: Vec3, ra: number, rb: number, sides = 12): this {
    const axis = normalize(sub(b, a));
    const helper: Vec3 = Math.abs(axis[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
    const u = normalize(cross(axis, helper));
    const v = cross(axis, u);
    const base = this.vertexCount;
    for (const [centre, radius] of [
      [a, ra],
      [b, rb],
    ] as Array<[Vec3, number]>) {
      for (let s = 0; s < sides; s++) {
        const phi = (2 * Math.PI * s) / sides;
        const offset = add(scale(u, radius * Math.cos(phi)), scale(v, radius * Math.sin(phi)));
        this.pts.push(...add(centre, offset));
      }
    }
    this.pts.push(...a, ...b);
    const capA = base + 2 * sides;
    const capB = capA + 1;
    for (let s = 0; s < sides; s++) {
      const i0 = base + s;
      const i1 = base + ((s + 1) % sides);
      const j0 = i0 + sides;
      const j1 = i1 + sides;
      this.tris.push(i0, j0, i1, i1, j0, j1, capA, i1, i0, capB, j0, j1);
    }
    return this;
  }
}
