#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs every benchmark, ours and a peer in the same run, and ends with a summary of every ratio and
# of each step's outcome. Exits 1 when a step failed (a benchmark whose answer was wrong included)
# or when the build holds nothing to run.
#   scripts/bench.sh [build-dir]        the full run (make bench: build-bench, Release)
#   BENCH_SMOKE=1 scripts/bench.sh DIR  every step once on tiny inputs, minutes in all: the CI test
# BENCH_REPETITIONS (10) and VIEWER_BENCH_SECONDS (10) size the full run.
set -euo pipefail
shopt -s nullglob
build=${1:-build-bench}
smoke=${BENCH_SMOKE:-0}
here=$(cd "$(dirname "$0")" && pwd)
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT

echo "CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(nproc) cores; $(c++ --version | head -n1)"
[[ $smoke == 1 ]] && echo "smoke run: each step once on tiny inputs; the numbers below are not measurements"

outcomes=()
status=0
# run_step NAME COMMAND...: runs it with its output shown and kept for the summary.
run_step() {
  local name=$1
  shift
  echo "== $name"
  if "$@" 2>&1 | tee "$logs/$name.log"; then
    outcomes+=("ok      $name")
  else
    outcomes+=("FAILED  $name (exit ${PIPESTATUS[0]})")
    status=1
  fi
}

binaries=("$build"/bin/*_bench)
if [[ ${#binaries[@]} == 0 ]]; then
  echo "bench.sh: no benchmark binaries in $build/bin (configure with IGNAV_BUILD_BENCHMARKS=ON, as the bench preset does)" >&2
  exit 1
fi
if [[ $smoke == 1 ]]; then
  bench_args=(--benchmark_min_time=0.001 --benchmark_repetitions=1)
else
  bench_args=(--benchmark_repetitions="${BENCH_REPETITIONS:-10}" --benchmark_report_aggregates_only=true)
fi
for b in "${binaries[@]}"; do
  run_step "$(basename "$b")" "$b" "${bench_args[@]}"
done

ignav="$build/bin/ignav"
if [[ -x $ignav ]]; then
  # OpenIGTLink on loopback against the reference library (linked into ignav for this).
  if [[ $smoke == 1 ]]; then
    run_step igtl "$ignav" bench igtl --messages 100 --flood 2000 --clients 2 --clients-seconds 0.2
  else
    run_step igtl "$ignav" bench igtl
  fi
  # The browser viewer: fps and frame-to-screen latency in headless Chromium.
  if [[ -f $build/share/ignav/web/index.html ]] && command -v chromium >/dev/null && [[ -d $here/../web/node_modules ]]; then
    b=$(realpath "$build")
    viewer_args=("${VIEWER_BENCH_SECONDS:-10}")
    [[ $smoke == 1 ]] && viewer_args=(1 smoke)
    run_step viewer env -C "$here/../web" IGNAV="$b/bin/ignav" IGNAV_WEB_DIR="$b/share/ignav/web" \
      CHROMIUM="$(command -v chromium)" IGNAV_TEST_DATA_DIR="$b/test-data" node tests/viewer.bench.mjs "${viewer_args[@]}"
  else
    outcomes+=("skipped viewer (needs the web build, chromium and web/node_modules: make deps installs them)")
  fi
else
  outcomes+=("skipped igtl, viewer ($ignav not built)")
fi

echo
echo "== summary: ours/peer of the median time (below 1: ours is faster), or of a rate where the line says so"
for log in "$logs"/*.log; do
  name=$(basename "$log" .log)
  # The benchmark binaries' ratio table (cmake/bench_main.cpp), the igtl bench's ratio lines, the
  # viewer's table. A step that printed none of them did not measure what it is for.
  lines=$(awk -v name="$name" '
    /^benchmark +peer +ours\/peer$/ { table = 1; next }
    table && NF == 3 { printf "  %-18s %-40s %-20s %s\n", name, $1, $2, $3; next }
    /ours\/reference/ { sub(/^ +/, ""); printf "  %-18s %s\n", name, $0; next }
    /^browser +volume/ { viewer = 1 }
    viewer { printf "  %-18s %s\n", name, $0 }
  ' "$log")
  if [[ -n $lines ]]; then
    echo "$lines"
  else
    echo "  $name: no ratio printed"
    outcomes+=("FAILED  $name (no ratio in its output)")
    status=1
  fi
done
echo
for o in "${outcomes[@]}"; do echo "$o"; done
exit $status
