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
exit $status
