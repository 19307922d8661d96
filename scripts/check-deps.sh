#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Checks the module dependency graph by grepping includes (run by ctest as `dependency_graph`):
#  - a module includes only ignav headers of the modules it may use (tracking does not use sim:
#    a real-camera user links no simulator; sim uses tracking, whose interfaces its devices serve);
#  - navigation knows no trackers, files or sockets: the app (or a test) feeds its Session frames;
#  - core's public headers include nothing but the standard library and Eigen;
#  - ITK appears in one translation unit of the library, libs/io/src/itk_adapter.cpp, and in the
#    bead benchmark's peer; neither includes Eigen.
set -euo pipefail
root=${1:-$(dirname "$0")/..}
cd "$root"
status=0
declare -A allowed=(
  [core]="core"
  [io]="core io"
  [tracking]="core io tracking"
  [robot]="core robot"
  [sim]="core io tracking robot xray laser sim"
  [calibration]="core calibration"
  [registration]="core registration"
  [streaming]="core tracking robot streaming"
  [imaging]="core imaging"
  [xray]="core xray"
  [laser]="core laser"
  [navigation]="core calibration registration imaging navigation"
  [viewer]="core io imaging navigation robot registration streaming tasks xray viewer"
  [demo]="core io tracking sim calibration navigation demo"
  [experiments]="core io tracking robot sim calibration registration imaging xray laser streaming tasks experiments"
  [tasks]="core io tracking robot sim calibration registration imaging xray laser streaming tasks"
)
for module in "${!allowed[@]}"; do
  [ -d "libs/$module" ] || continue
  while IFS= read -r line; do
    file=${line%%:*}
    used=$(sed -E 's|.*#include "ignav/([a-z_]+)/.*|\1|' <<<"$line")
    ok=" ${allowed[$module]} "
    # A module's tests and benchmarks may also read test data (io) and build scenes (sim); its library may not.
    [[ $file == libs/$module/tests/* || $file == libs/$module/bench/* ]] && ok+="io sim "
    if [[ $ok != *" $used "* ]]; then
      echo "dependency: $file includes ignav/$used, but $module may use only: ${allowed[$module]}"
      status=1
    fi
  done < <(grep -rnE '#include "ignav/[a-z_]+/' "libs/$module" || true)
done
codec="libs/streaming/src/igtl.cpp libs/streaming/src/tracking_messages.cpp libs/streaming/src/viewer_command.cpp
       libs/streaming/include/ignav/streaming/igtl.hpp libs/streaming/include/ignav/streaming/tracking_messages.hpp
       libs/streaming/include/ignav/streaming/viewer_command.hpp"
# shellcheck disable=SC2086
if grep -nE '#include (<boost|"ignav/(tracking|streaming/(igtl_server|igtl_tracker|web_server)))' $codec; then
  echo "dependency: the streaming codec is pure (core only): no sockets, no trackers, no servers"
  status=1
fi
if grep -nE 'ignav::sim' libs/tracking/CMakeLists.txt; then
  echo "dependency: the tracking library must not link the simulator (only its tests and benchmarks may)"
  status=1
fi
if grep -rnE '#include <(itk|vtk|opencv2|CLI|nlohmann|spdlog)' libs/core; then
  echo "dependency: core must depend on Eigen and the standard library only"
  status=1
fi
if [ -d libs/calibration ] && grep -rnE '#include <(itk|vtk|opencv2)' libs/calibration/include; then
  echo "dependency: calibration's public headers take Eigen types; OpenCV stays in its sources"
  status=1
fi
itk_users=$(grep -rlE '#include <itk' libs apps | sort | tr '\n' ' ')
if [ "$itk_users" != "libs/io/src/itk_adapter.cpp libs/tasks/bench/itk_peer.cpp libs/xray/bench/itk_drr_peer.cpp " ]; then
  echo "dependency: ITK headers must appear only in libs/io/src/itk_adapter.cpp (and the benchmark peers libs/tasks/bench/itk_peer.cpp, libs/xray/bench/itk_drr_peer.cpp), found in: $itk_users"
  status=1
fi
if grep -nE '#include (<Eigen|"ignav/core/(frames|rigid|volume|mesh)\.hpp")' libs/io/src/itk_adapter.cpp libs/io/src/itk_adapter.hpp \
     libs/tasks/bench/itk_peer.cpp libs/tasks/bench/itk_peer.hpp libs/xray/bench/itk_drr_peer.cpp libs/xray/bench/itk_drr_peer.hpp; then
  echo "dependency: the ITK adapter must not see system Eigen (ITK 5.2 bundles its own)"
  status=1
fi
if grep -rnE 'std::(cout|cerr)|printf\(|std::exit|abort\(' libs/*/src libs/*/include; then
  echo "libraries never print, exit or abort"
  status=1
fi
# The app is wiring (threads, sockets, files, the command line); what it does lives in libraries.
app_lines=$(cat apps/ignav/*.cpp apps/ignav/*.hpp | wc -l)
if [ "$app_lines" -ge 3000 ]; then
  echo "apps/ignav holds $app_lines lines: it is wiring, under 3,000; move the logic into a library"
  status=1
fi
# No function in the app longer than 80 lines: a function starts on a line at column 0 that ends
# with '{' and is not a namespace, class, struct or enum, and ends where its braces balance
# (namespaces' own braces aside).
long=$(awk '
  FNR == 1 { depth = 0; start = 0 }
  {
    line = $0
    gsub(/"([^"\\]|\\.)*"/, "\"\"", line); gsub(/'"'"'([^'"'"'\\]|\\.)*'"'"'/, "0", line); sub(/\/\/.*/, "", line)
    if (line ~ /^namespace .*\{ *$/ || line ~ /^\} *$/ && depth == 0) next  # namespaces do not nest functions
    if (!start && depth == 0 && line ~ /^[A-Za-z].*\{ *$/ && line !~ /^(class|struct|enum|union|extern|template)/) { start = FNR; name = line }
    n = gsub(/\{/, "{", line); m = gsub(/\}/, "}", line); depth += n - m
    if (start && depth == 0) { if (FNR - start + 1 > max) printf "%s:%d: %d lines: %s\n", FILENAME, start, FNR - start + 1, substr(name, 1, 90); start = 0 }
  }' max="${IGNAV_MAX_FUNCTION_LINES:-80}" apps/ignav/*.cpp)
if [ -n "$long" ]; then
  echo "$long"
  echo "functions in apps/ignav longer than 80 lines: split them, or move their logic into a library"
  status=1
fi
[ $status -eq 0 ] && echo "dependency graph OK"
exit $status
