// SPDX-License-Identifier: BSD-3-Clause
// What a tracker emits each frame: plain data shared by sim, tracking, io (recordings) and apps.
#pragma once

#include <string_view>
#include <vector>

#include "ignav/core/frames.hpp"
#include "ignav/core/stamped.hpp"

namespace ignav {

/// PLUS spells these OK, MISSING, OUT_OF_VIEW, INVALID in recordings. `ambiguous` is a pose that
/// two solutions explain equally well (a lone planar marker): never a valid pose; recordings write
/// it as INVALID, which is what PLUS and Slicer understand.
enum class ToolStatus { ok, missing, out_of_view, invalid, ambiguous };
[[nodiscard]] std::string_view to_string(ToolStatus status) noexcept;

struct ToolPose {
  FrameId tool;
  Rigid3 T_tracker_tool = Rigid3::Identity();  ///< meaningful only when status is ok
  ToolStatus status = ToolStatus::ok;
  double quality_rms_mm = 0.0;  ///< as reported by the device (marker fit residual)
};

struct TrackingFrame {
  Clock::time_point stamp;  ///< when the measurement was taken (latency already removed)
  FrameId tracker{"Tracker"};
  std::vector<ToolPose> tools;  ///< every configured tool, visible or not
};

}  // namespace ignav
