// SPDX-License-Identifier: BSD-3-Clause
// What the end-to-end tests share: start an ignav command that serves the viewer, open it in
// headless Chromium (Debian's, through playwright-core), and check things with clear messages.
import { spawn } from 'node:child_process';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

export const env = (name) => {
  const value = process.env[name];
  if (!value) throw new Error(`set ${name} (ctest does)`);
  return value;
};

export const artifacts = () => {
  const dir = process.env.ARTIFACTS ?? '/tmp/ignav-web-artifacts';
  mkdirSync(dir, { recursive: true });
  return dir;
};

/** Runs `ignav ARGS --json --port 0`, resolves with the URL it prints, and the process. */
export function serve(args) {
  return new Promise((resolve, reject) => {
    const child = spawn(env('IGNAV'), [...args, '--json', '--port', '0', '--web-dir', env('IGNAV_WEB_DIR')], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    let err = '';
    child.stderr.on('data', (d) => {
      err += d;
      process.stderr.write(`[ignav] ${d}`);
    });
    child.stdout.on('data', (d) => {
      out += d;
      // The first thing on stdout is one JSON object (printed indented); it is whole at its closing brace.
      const end = out.indexOf('\n}');
      if (end >= 0) resolve({ child, info: JSON.parse(out.slice(0, end + 2)), stderr: () => err });
    });
    child.on('exit', (code) => reject(new Error(`ignav ${args[0]} exited (${code}) before serving: ${err}`)));
  });
}

/** Headless Chromium with WebGL2 on SwiftShader; with { webgl: false }, as a machine without a
 * GPU runs it: no WebGL, the page composited in software. */
export async function openBrowser({ webgl = true } = {}) {
  const graphics = webgl ? ['--enable-unsafe-swiftshader', '--use-angle=swiftshader'] : ['--disable-gpu', '--disable-software-rasterizer'];
  return chromium.launch({
    executablePath: env('CHROMIUM'),
    args: ['--no-sandbox', ...graphics, '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'],
  });
}

/** A page at the URL, waited on until the viewer says it is ready (or failed). Loading it must
 * print no error to the console: a failed request (the browser's own favicon fetch included, which
 * no response handler sees) shows there as "Failed to load resource". */
export async function openViewer(browser, url) {
  const page = await browser.newPage({ viewport: { width: 1024, height: 640 } });
  page.on('pageerror', (e) => console.error(`page error: ${e.message}`));
  const loadErrors = [];
  const onConsole = (m) => {
    if (m.type() === 'error') loadErrors.push(`${m.text()} (${m.location()?.url ?? ''})`);
  };
  page.on('console', onConsole);
  await page.goto(url);
  await page.waitForFunction(() => window.ignav && (window.ignav.ready || window.ignav.error), null, { timeout: 90_000 });
  const error = await page.evaluate(() => window.ignav.error);
  if (error) throw new Error(`the viewer failed: ${error}`);
  await page.waitForTimeout(300);  // the favicon is fetched after the load event
  page.off('console', onConsole);
  check(loadErrors.length === 0, `${new URL(url).pathname}${new URL(url).search} loads with no console error${loadErrors.length ? `: ${loadErrors.join('; ')}` : ''}`);
  return page;
}

/** The pointer's colour (PALETTE.pointer in web/src/palette.ts): how many pixels of it the Canvas 2D
 * views show, within a few levels of it (edges blend into what lies beside them), and whether the
 * page showed the pointer as current in that same picture. */
export const POINTER_RGB = [255, 215, 40];
export const pointerPixels = (page) => page.evaluate((rgb) => {
  const c = window.ignav.mode.views.canvas;
  const d = c.getContext('2d', { alpha: false, willReadFrequently: true }).getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - rgb[0]) < 6 && Math.abs(d[i + 1] - rgb[1]) < 6 && Math.abs(d[i + 2] - rgb[2]) < 6) n++;
  return { pixels: n, visible: window.ignav.mode.shown.visible, banner: window.ignav.mode.shown.banner };
}, POINTER_RGB);

/** The pointer's pixels on the first picture (polled for up to 10 s) whose pointer was `visible`:
 * on a loaded machine a late frame can show the pointer as stale for a moment. */
export async function pointerPixelsWhen(page, visible) {
  let last;
  for (const end = Date.now() + 10_000; Date.now() < end; await page.waitForTimeout(100)) {
    last = await pointerPixels(page);
    if (last.visible === visible) return last;
  }
  return last;
}

let failures = 0;
export function check(ok, message) {
  if (ok) {
    console.log(`ok   ${message}`);
  } else {
    failures++;
    console.error(`FAIL ${message}`);
  }
}
export const near = (a, b, tol) => a.length === b.length && a.every((v, i) => Math.abs(v - b[i]) <= tol);

/** Counts an exception as a failure, with its message, so `finish` reports it. */
export function failed(error) {
  failures++;
  console.error(`FAIL ${error.stack ?? error}`);
}

export async function finish(browser, child, name) {
  await browser?.close();
  child?.kill('SIGINT');
  if (failures > 0) {
    console.error(`${name}: ${failures} check(s) failed; screenshots in ${artifacts()}`);
    process.exit(1);
  }
  console.log(`${name}: all checks passed`);
}

export const shot = (page, name) => page.screenshot({ path: join(artifacts(), `${name}.png`) });
