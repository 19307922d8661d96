#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs every benchmark binary (ours and a peer in the same run) and prints the ours/peer ratios.
set -euo pipefail
build=${1:-build-bench}
echo "CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(nproc) cores; $(c++ --version | head -n1)"
status=0
for b in "$build"/bin/*_bench; do
  echo "== $(basename "$b")"
  "$b" --benchmark_repetitions="${BENCH_REPETITIONS:-10}" --benchmark_report_aggregates_only=true || status=1
done
# The browser viewer: fps and frame-to-screen latency in headless Chromium.
if [[ -x "$build/bin/ignav" && -f "$build/share/ignav/web/index.html" ]] && command -v chromium >/dev/null; then
  echo "== viewer"
  b=$(realpath "$build")
  (cd "$(dirname "$0")/../web" && IGNAV="$b/bin/ignav" IGNAV_WEB_DIR="$b/share/ignav/web" CHROMIUM="$(command -v chromium)" \
    IGNAV_TEST_DATA_DIR="$b/test-data" node tests/viewer.bench.mjs "${VIEWER_BENCH_SECONDS:-10}") || status=1
fi
exit $status
