// SPDX-License-Identifier: BSD-3-Clause
// Bundles the viewer into one folder that `ignav plan` and `ignav navigate` serve offline:
//   node build.mjs --outdir DIR
import { build } from 'esbuild';
import { copyFileSync, mkdirSync, readdirSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const flag = process.argv.indexOf('--outdir');
const outdir = flag > 0 ? process.argv[flag + 1] : join(here, 'dist');
mkdirSync(outdir, { recursive: true });

await build({
  entryPoints: [join(here, 'src', 'main.ts')],
  bundle: true,
  format: 'esm',
  target: 'es2022',
  minify: true,
  sourcemap: true,
  outfile: join(outdir, 'app.js'),
  logLevel: 'warning',
});
for (const file of readdirSync(join(here, 'public'))) copyFileSync(join(here, 'public', file), join(outdir, file));
console.log(`web: bundled the viewer into ${outdir}`);
