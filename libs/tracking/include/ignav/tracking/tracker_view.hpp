// SPDX-License-Identifier: BSD-3-Clause
// What the camera sees, for a person checking the setup ("does the camera see my markers?"): the
// image, downscaled, with every detected marker outlined and numbered (in its tool's colour, grey
// for a marker of no tool) and each tracked tool's axes and name drawn at its origin.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "ignav/io/camera_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/tracking/marker_tracker.hpp"

namespace ignav::tracking {

struct TrackerViewOptions {
  int max_width = 320;   ///< px; the image is scaled down to this width (never up)
  double axis_mm = 30.0;  ///< length of each tool axis drawn (x red, y green, z blue)
};

/// A BGR image: `image` (8-bit grey or BGR) scaled to at most max_width, with `frame`'s markers
/// and tools drawn on it. Tools are matched to `frame.tools` by position in `tools`. An empty
/// image gives an empty result.
[[nodiscard]] cv::Mat draw_tracker_view(const cv::Mat& image, const MarkerFrame& frame, const std::vector<io::ToolDefinition>& tools,
                                        const io::CameraIntrinsics& camera, const TrackerViewOptions& options = {});

/// A grey placeholder of the view's size saying why there is no picture yet.
[[nodiscard]] cv::Mat tracker_view_placeholder(const std::string& text, int width = 320, int height = 240);

}  // namespace ignav::tracking
