// SPDX-License-Identifier: BSD-3-Clause
// What the camera sees, for a person checking the setup ("does the camera see my markers?"): the
// image, downscaled, with every detected marker outlined and numbered (in its tool's colour, grey
// for a marker of no tool) and each tracked tool's axes and name drawn at its origin.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <string>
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

/// The view as a JPEG for a page, kept up to date from a camera tracker's observer: observe() is
/// called on the tracking thread with every image and redraws at most once per period (about 1 ms
/// at 320 px); jpeg() may be called from any thread and gives the latest (a placeholder at first).
class TrackerViewFeed {
 public:
  TrackerViewFeed(std::vector<io::ToolDefinition> tools, io::CameraIntrinsics camera,
                  std::chrono::milliseconds period = std::chrono::milliseconds(250), TrackerViewOptions options = {});
  void observe(const cv::Mat& image, const MarkerFrame& frame);
  [[nodiscard]] std::shared_ptr<const std::string> jpeg() const;
  /// Views drawn from camera images so far (the placeholder not counted).
  [[nodiscard]] std::size_t views() const;

 private:
  std::vector<io::ToolDefinition> tools_;
  io::CameraIntrinsics camera_;
  std::chrono::milliseconds period_;
  TrackerViewOptions options_;
  std::chrono::steady_clock::time_point last_{};  ///< the observing thread's only
  mutable std::mutex mutex_;
  std::shared_ptr<const std::string> jpeg_;
  std::size_t views_ = 0;
};

}  // namespace ignav::tracking
