// SPDX-License-Identifier: BSD-3-Clause
// What the ignav server sends the page (all coordinates patient LPS millimetres).
import type { Vec3 } from './geometry';

export interface CtDescription {
  name: string;
  url: string;
  dimensions: Vec3;
  spacing_mm: Vec3;
  origin_lps_mm: Vec3;
  /** Row-major 3x3: its columns are the i, j, k axes in LPS. */
  direction: number[];
  window: { min: number; max: number };
  range: { min: number; max: number };
}

export interface PlanPoint {
  label: string;
  p_lps_mm: Vec3;
}
export interface Trajectory {
  label: string;
  entry_lps_mm: Vec3;
  target_lps_mm: Vec3;
}
export interface Plan {
  fiducials: PlanPoint[];
  targets: PlanPoint[];
  trajectories: Trajectory[];
}

export interface Session {
  mode: 'plan' | 'navigate';
  ct: CtDescription;
  plan: Plan;
  plan_path?: string;
  [key: string]: unknown;
}

export async function getJson<T>(url: string): Promise<T> {
  const response = await fetch(url, { cache: 'no-store' });
  const body = await response.json();
  if (!response.ok) throw new Error(body.error ?? `${url}: HTTP ${response.status}`);
  return body as T;
}

export async function postJson<T>(url: string, payload: unknown): Promise<T> {
  const response = await fetch(url, { method: 'POST', body: JSON.stringify(payload), headers: { 'Content-Type': 'application/json' } });
  const body = await response.json();
  if (!response.ok) throw new Error(body.error ?? `${url}: HTTP ${response.status}`);
  return body as T;
}
