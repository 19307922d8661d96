// SPDX-License-Identifier: BSD-3-Clause
// How the hold-to-act triggers (the dwell trigger that captures fiducial touches, the virtual
// keyboard) tell a camera's dropout from the pointer's absence: one rule for both.
#pragma once

#include <chrono>

namespace ignav::navigation::dropouts {

/// The pointer reported not seen for longer than this restarts a hold; a missed frame or two does not.
inline constexpr std::chrono::milliseconds kMaxGap{300};
/// No frame at all for this long (a stalled tracker) restarts it too. Shorter silences, without a
/// report of the pointer missing, are a slow tracker's frames and keep the hold.
inline constexpr std::chrono::milliseconds kMaxSilence{2000};

}  // namespace ignav::navigation::dropouts
