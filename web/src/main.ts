// SPDX-License-Identifier: BSD-3-Clause
// The page's entry: ask the server what this session is (planning or navigation), load the CT,
// and start that mode. `window.ignav` exposes the live state to end-to-end tests.
import { type Session, getJson } from './api';
import { startNavigator } from './navigator';
import { startPlanner } from './planner';
import { setStatus } from './ui';
import { Viewer } from './viewer';

declare global {
  interface Window {
    ignav: { ready: boolean; error?: string; viewer?: Viewer; session?: Session; mode?: unknown };
  }
}

window.ignav = { ready: false };

async function main(): Promise<void> {
  const session = await getJson<Session>('/api/session');
  window.ignav.session = session;
  const canvas = document.getElementById('gl') as HTMLCanvasElement;
  setStatus(`loading ${session.ct.name} ...`);
  const viewer = await Viewer.create(canvas, session.ct, { meshThicknessOn2D: session.mode === 'plan' ? 3 : Infinity });
  window.ignav.viewer = viewer;
  window.ignav.mode = session.mode === 'plan' ? startPlanner(viewer, session) : startNavigator(viewer, session);
  window.ignav.ready = true;
}

main().catch((e: Error) => {
  window.ignav.error = e.message;
  setStatus(`error: ${e.message}`, true);
});
