// SPDX-License-Identifier: BSD-3-Clause
// Where the simulated world puts the patient: the one placement the demo, `ignav navigate
// --tracker sim` and the webcam demo share.
#pragma once

#include "ignav/core/frames.hpp"
#include "ignav/core/volume.hpp"

namespace ignav::sim {

/// T_device_image for a simulated device (an optical tracker, a webcam) looking at a patient's
/// volume: the volume's centre distance_mm in front of it (along its z), the patient's superior
/// side (LPS +z) towards it and the anterior side (LPS -y) along its +y (down in a camera image).
[[nodiscard]] Rigid3 volume_facing_device(const Volume& volume, double distance_mm);

}  // namespace ignav::sim
