#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The demo until the navigation application lands: the simulated world and the real LEGO CT.
#   1. the real LEGO phantom CT (DICOM, read by ImagePositionPatient) and a conversion to NRRD;
#   2. the three simulated scans of the same kind of phantom, with ground truth and markups;
#   3. a simulated tracker recording of a pointer being pivoted, as a PLUS sequence file.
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

step "Done. Open the volumes and markups in 3D Slicer, or replay the recording with its Sequences module:"
ls -1 "$out"
