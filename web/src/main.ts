// SPDX-License-Identifier: BSD-3-Clause
// The page's entry: ask the server what this session is (planning or navigation), load the CT,
// and start that mode. `window.ignav` exposes the live state to end-to-end tests.
import { type Session, getJson } from './api';
import { startNavigator } from './navigator';
import { type Voxels, loadNifti } from './nifti';
import { startPlanner } from './planner';
import { setStatus } from './ui';
import { Viewer } from './viewer';

declare global {
  interface Window {
    ignav: { ready: boolean; error?: string; viewer?: Viewer; session?: Session; mode?: unknown };
  }
}

window.ignav = { ready: false };

function webgl2(): boolean {
  return document.createElement('canvas').getContext('webgl2') !== null;
}

async function main(): Promise<void> {
  const session = await getJson<Session>('/api/session');
  window.ignav.session = session;
  const canvas = document.getElementById('gl') as HTMLCanvasElement;
  setStatus(`loading ${session.ct.name} ...`);
  if (session.mode === 'plan') {
    if (!webgl2()) throw new Error('planning needs WebGL2, which this browser does not give (a machine without a GPU, or hardware acceleration turned off); navigation works without it');
    const viewer = await Viewer.create(canvas, session.ct, { meshThicknessOn2D: 3 });
    window.ignav.viewer = viewer;
    window.ignav.mode = startPlanner(viewer, session);
  } else {
    // Navigation works without WebGL too: the Canvas 2D views then draw from voxels read here.
    let viewer: Viewer | null = null;
    let noWebgl = '';
    if (webgl2()) {
      try {
        viewer = await Viewer.create(canvas, session.ct, { meshThicknessOn2D: Infinity });
      } catch (e) {
        noWebgl = `NiiVue could not start (${(e as Error).message})`;
      }
    } else {
      noWebgl = 'this browser gives no WebGL2 (a machine without a GPU, or hardware acceleration turned off)';
    }
    if (!viewer) canvas.style.display = 'none';
    const voxels = viewer
      ? { data: viewer.volume.img as Voxels['data'], slope: viewer.volume.hdr?.scl_slope ?? 1, intercept: viewer.volume.hdr?.scl_inter ?? 0 }
      : await loadNifti(session.ct);
    window.ignav.viewer = viewer ?? undefined;
    window.ignav.mode = startNavigator(viewer, session, voxels, noWebgl);
  }
  window.ignav.ready = true;
}

main().catch((e: Error) => {
  window.ignav.error = e.message;
  setStatus(`error: ${e.message}`, true);
});
