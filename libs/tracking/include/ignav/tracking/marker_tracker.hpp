// SPDX-License-Identifier: BSD-3-Clause
// Optical tracking with printed ArUco markers: detection (OpenCV aruco, 4.6 API), planar pose by
// IPPE, and multi-marker rigid tools solved from all their visible corners at once.
//
// A lone planar marker has two poses that explain its corners almost equally well (the planar
// ambiguity). The tracker picks between them with the tool's other markers, then with the previous
// frame's pose; if neither decides, the tool is reported `ambiguous`, never as a valid pose.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/tracking_frame.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/tracking/detection.hpp"
#include "ignav/tracking/pose_filter.hpp"

namespace ignav::tracking {

struct MarkerTrackerOptions {
  bool refine_corners = true;        ///< sub-pixel corner refinement (window sized to the marker)
  /// A lone marker's two IPPE solutions are ambiguous when the second reprojects within this factor
  /// of the first (both errors in px, the first floored at 0.1 px).
  double ambiguity_ratio = 3.0;
  /// The previous frame's pose resolves an ambiguity when one solution is within this angle of it
  /// and the other is at least twice as far. History is forgotten as soon as the tool is not seen.
  double history_max_angle_rad = 0.35;
  std::optional<std::string> reference;  ///< report poses as T_reference_tool (dynamic reference frame)

  /// Search each tool first in a window around where its markers were in the last frame (grown by
  /// search_margin of their extent on each side, plus 8 px), and fall back to the whole image when
  /// fewer of a tool's markers are found there than last time. While a tool or one of its markers
  /// is out of view, the whole image is searched anyway every full_search_every frames, so a tool
  /// coming into view is found within that many frames; with every marker in view, only the
  /// windows are searched until one goes missing.
  bool search_near_last = true;
  double search_margin = 0.5;
  int full_search_every = 10;
  /// OpenCV 4.6's aruco3 detection (see MarkerDetectionOptions): faster for large markers; markers
  /// smaller than aruco3_min_marker_fraction of the image's larger side are not found.
  bool aruco3 = false;
  double aruco3_min_marker_fraction = 0.02;
  /// Temporal filter of each tool's pose (off by default; see pose_filter.hpp for the lag it adds).
  /// The filter is reset whenever the tool is not tracked.
  std::optional<OneEuroOptions> filter;
};

/// Per tool per frame.
struct ToolEstimate {
  FrameId tool;
  ToolStatus status = ToolStatus::missing;  ///< ok, missing (not visible), ambiguous
  Rigid3 T_camera_tool = Rigid3::Identity();
  double rms_px = 0.0;       ///< reprojection RMS over the corners used
  int markers = 0;           ///< markers used
  double second_rms_px = 0.0;  ///< the other IPPE solution's RMS (lone markers), for diagnostics
};

struct MarkerFrame {
  Clock::time_point stamp;
  std::vector<MarkerObservation> markers;  ///< everything detected, including markers of no tool
  std::vector<ToolEstimate> tools;         ///< one per configured tool, in configuration order
  /// The TrackingFrame the rest of ignav consumes: T_camera_tool, or T_reference_tool when a
  /// reference is configured (then the reference tool itself is left out, and every tool is
  /// missing while the reference is not seen).
  TrackingFrame tracking;
  /// How the markers were found: the whole image, or only windows near the last positions.
  bool full_search = true;
  int search_windows = 0;
};

class MarkerTracker {
 public:
  /// invalid_argument when the tools use different dictionaries, two tools share a marker id, the
  /// reference names no tool, or the intrinsics are not a camera.
  [[nodiscard]] static Result<MarkerTracker> create(std::vector<io::ToolDefinition> tools, const io::CameraIntrinsics& camera,
                                                    const MarkerTrackerOptions& options = {});

  /// Detects and solves every tool in one grey or colour image (8-bit).
  [[nodiscard]] Result<MarkerFrame> track(const cv::Mat& image, Clock::time_point stamp);

  /// Solves the tools from given detections (no image): the pose part alone, for tests and replay.
  [[nodiscard]] MarkerFrame solve(std::vector<MarkerObservation> markers, Clock::time_point stamp);

  [[nodiscard]] const std::vector<io::ToolDefinition>& tools() const { return tools_; }
  [[nodiscard]] const io::CameraIntrinsics& camera() const { return camera_; }

 private:
  MarkerTracker(std::vector<io::ToolDefinition> tools, const io::CameraIntrinsics& camera, const MarkerTrackerOptions& options,
                MarkerDetector detector);
  [[nodiscard]] std::vector<cv::Rect> search_windows(const cv::Size& image) const;
  void remember_where(const std::vector<MarkerObservation>& markers);

  std::vector<io::ToolDefinition> tools_;
  io::CameraIntrinsics camera_;
  MarkerTrackerOptions options_;
  cv::Mat K_, D_;
  std::map<int, std::pair<std::size_t, std::size_t>> marker_index_;  ///< id -> (tool, marker)
  std::vector<std::optional<Rigid3>> previous_;                      ///< last ok pose per tool (unfiltered)
  std::vector<PoseFilter> filters_;                                  ///< per tool, when filtering
  MarkerDetector detector_;
  struct Seen {
    cv::Rect2d box;  ///< bounding box of the tool's detected corners, px
    int markers = 0;
    double min_side_px = 0;  ///< the smallest of its markers' mean side lengths
  };
  std::vector<std::optional<Seen>> seen_;  ///< per tool, from the last tracked image
  int frames_since_full_ = 0;
};

}  // namespace ignav::tracking
