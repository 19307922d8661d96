// SPDX-License-Identifier: BSD-3-Clause
// The page's entry: ask the server what this session is (planning, the needle robot, an X-ray
// registration, or navigation), load the CT,
// and start that mode. `window.ignav` exposes the live state to end-to-end tests.
import { getJson } from './api';
import type { Session } from './protocol';
import { startNavigator } from './navigator';
import { type Voxels, loadNifti } from './nifti';
import { startPlanner } from './planner';
import { startRobotPanel } from './robot';
import { startXrayPanel } from './xray';
import { softwareWebgl } from './slices';
import { setStatus } from './ui';
import { Viewer } from './viewer';

declare global {
  interface Window {
    ignav: { ready: boolean; error?: string; viewer?: Viewer; session?: Session; mode?: unknown; robot?: unknown };
  }
}

window.ignav = { ready: false };

/** This browser's WebGL2, asked of a context made for the question and then let go: null where
 * there is none, else whether it draws on the CPU and the renderer's name. */
function webgl2(): { software: boolean; renderer: string } | null {
  const gl = document.createElement('canvas').getContext('webgl2');
  if (!gl) return null;
  const answer = softwareWebgl(gl);
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return answer;
}

async function main(): Promise<void> {
  const session = await getJson<Session>('/api/session');
  window.ignav.session = session;
  const canvas = document.getElementById('gl') as HTMLCanvasElement;
  setStatus(`loading ${session.ct.name} ...`);
  if (session.mode === 'plan' || session.mode === 'robot') {
    if (!webgl2()) throw new Error('planning needs WebGL2, which this browser does not give (a machine without a GPU, or hardware acceleration turned off); navigation works without it');
    const viewer = await Viewer.create(canvas, session.ct, { meshThicknessOn2D: 3 });
    window.ignav.viewer = viewer;
    const planner = startPlanner(viewer, session);
    window.ignav.mode = planner;
    if (session.mode === 'robot') window.ignav.robot = startRobotPanel(viewer, session, planner);
  } else if (session.mode === 'xray') {
    if (!webgl2()) throw new Error('the X-ray page needs WebGL2 for the CT and the guide in 3D, which this browser does not give; the overlays are also written as PNG files');
    const viewer = await Viewer.create(canvas, session.ct, { meshThicknessOn2D: 3 });
    window.ignav.viewer = viewer;
    window.ignav.mode = startXrayPanel(viewer, session);
  } else {
    // Navigation works without WebGL too: the Canvas 2D views then draw from voxels read here.
    // Where WebGL draws on the CPU, NiiVue is not started unless the address asks for it
    // (?renderer=webgl): its work on the volume keeps software WebGL busy for tens of
    // seconds, in which the page draws nothing, and the Canvas 2D views are faster there anyway.
    const gl = webgl2();
    const asked = new URLSearchParams(location.search).get('renderer');
    let viewer: Viewer | null = null;
    let noWebgl = '';
    let webglOnReload = false; // WebGL is there, NiiVue not started: choosing it reloads with it
    if (!gl) {
      noWebgl = 'no WebGL views: this browser gives no WebGL2 (a machine without a GPU, or hardware acceleration turned off)';
    } else if (gl.software && asked !== 'webgl') {
      noWebgl = `WebGL here draws on the CPU (${gl.renderer}), so NiiVue is not started`;
      webglOnReload = true;
    } else {
      try {
        viewer = await Viewer.create(canvas, session.ct, { meshThicknessOn2D: Infinity });
      } catch (e) {
        noWebgl = `no WebGL views: NiiVue could not start (${(e as Error).message})`;
      }
    }
    if (!viewer) canvas.style.display = 'none';
    const voxels = viewer
      ? { data: viewer.volume.img as Voxels['data'], slope: viewer.volume.hdr?.scl_slope ?? 1, intercept: viewer.volume.hdr?.scl_inter ?? 0 }
      : await loadNifti(session.ct);
    window.ignav.viewer = viewer ?? undefined;
    window.ignav.mode = startNavigator(viewer, session, voxels, { noWebgl, webglOnReload });
  }
  window.ignav.ready = true;
}

main().catch((e: Error) => {
  window.ignav.error = e.message;
  setStatus(`error: ${e.message}`, true);
});
