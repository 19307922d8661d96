#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# A tour of the toolkit's commands on the simulated world and the real LEGO CT (`make tour`);
# `make demo` is the navigation application itself.
#   1. the real LEGO phantom CT (DICOM, read by ImagePositionPatient) and a conversion to NRRD;
#   2. the three simulated scans of the same kind of phantom, with ground truth and markups;
#   3. a simulated tracker recording of a pointer being pivoted, as a PLUS sequence file;
#   4. the simulated webcam: calibration from rendered checkerboard images, then marker tracking.
set -euo pipefail
build=${1:-build}
ignav="$build/bin/ignav"
out="$build/demo"
mkdir -p "$out"
step() { printf '\n== %s\n' "$*"; }

step "Real CT of a LEGO phantom (108 DICOM slices, sorted by ImagePositionPatient)"
"$ignav" info "$build/test-data/lego_phantom_ct"
"$ignav" convert --quiet "$build/test-data/lego_phantom_ct" "$out/lego_real.nrrd"
echo "converted to $out/lego_real.nrrd"

for scan in aligned angled rice; do
  step "Simulated LEGO phantom CT: $scan scan"
  "$ignav" sim phantom --scan "$scan" -o "$out/lego_$scan.nrrd" --truth "$out/lego_$scan.truth.json" \
    --fiducials "$out/lego_$scan.mrk.json"
  "$ignav" info "$out/lego_$scan.nrrd"
  "$ignav" info "$out/lego_$scan.mrk.json"
done

step "Simulated optical tracker: a pointer pivoted for 10 s at 60 Hz (PLUS sequence file)"
"$ignav" sim tracker --motion pivot --duration 10 -o "$out/pivot.igs.mha" --truth "$out/pivot.truth.json"
"$ignav" info "$out/pivot.igs.mha"

step "Simulated webcam: 15 views of a checkerboard, then Zhang's calibration from the images"
"$ignav" sim camera --board chessboard:9x6 --square-mm 25 --views 15 -o "$out/calib"
"$ignav" calibrate camera --images "$out/calib/*.png" --board chessboard:9x6 --square-mm 25 -o "$out/camera.yml"
echo "true camera:"
"$ignav" info "$out/calib/camera_true.yml"

step "Tracking a two-marker pointer relative to a reference marker in the simulated webcam"
cat > "$out/tools.json" <<'JSON'
{"tools": [
  {"name": "Reference", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 60}]},
  {"name": "Stylus", "dictionary": "DICT_4X4_50", "markers": [{"id": 5, "size_mm": 40},
    {"id": 6, "size_mm": 40, "T_tool_marker": [1,0,0,60, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]}
]}
JSON
"$ignav" track --camera sim --intrinsics "$out/camera.yml" --tools "$out/tools.json" --reference Reference \
  --frames 90 --record "$out/tracking.igs.mha"
"$ignav" info "$out/tracking.igs.mha"

step "Done. Open the volumes and markups in 3D Slicer, or replay the recordings with its Sequences module:"
ls -1 "$out"
