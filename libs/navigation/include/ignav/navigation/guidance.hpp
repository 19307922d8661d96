// SPDX-License-Identifier: BSD-3-Clause
// The pointer in the image (dynamic reference frame) and guidance to the plan.
//
// Everything is relative to the reference tool: T_image_pointer = T_image_reference (the
// registration) * inverse(T_tracker_reference) * T_tracker_pointer, so moving the camera or the
// patient with the reference attached keeps the registration. A pose is shown as current only when
// both tools were seen in the latest frame and that frame is younger than the validity window; the
// caller decides with its own clock (`now`), so a tracker that stops sending goes stale by itself.
#pragma once

#include <chrono>
#include <optional>
#include <string_view>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/tracking_frame.hpp"

namespace ignav::navigation {

struct PointerSetup {
  FrameId pointer{"Stylus"};
  /// The dynamic reference frame; an empty name navigates in the tracker frame (no DRF: moving
  /// the camera then moves the image).
  FrameId reference{"Reference"};
  Eigen::Vector3d p_pointer_tip = Eigen::Vector3d::Zero();  ///< the tip in the pointer frame (pivot calibration)
  Rigid3 T_image_reference = Rigid3::Identity();            ///< the registration (image LPS <- reference)
  std::chrono::milliseconds validity{250};                  ///< older poses are not current
};

enum class Visibility {
  ok,                  ///< seen, fresh: show it as current
  pointer_not_seen,    ///< the latest frame says the pointer is missing, out of view or invalid
  reference_not_seen,  ///< the pointer is seen, the reference is not: no image position
  stale,               ///< the latest frame is older than the validity window
  no_data,             ///< no frame yet
  /// Seen and fresh, but the tip is not calibrated or the image not registered yet: nothing can be
  /// shown in the image. locate_pointer never says it (it knows no readiness); the Session does.
  unregistered,
};
[[nodiscard]] std::string_view to_string(Visibility v) noexcept;

struct PointerView {
  Visibility visibility = Visibility::no_data;
  std::chrono::nanoseconds age{0};  ///< now - the latest frame's stamp
  /// Meaningful only when visibility is ok.
  Rigid3 T_image_pointer = Rigid3::Identity();
  Rigid3 T_reference_pointer = Rigid3::Identity();
  Eigen::Vector3d tip_image = Eigen::Vector3d::Zero();
  /// Unit direction the pointer points in, in the image: from the pointer's origin to its tip
  /// (the pointer frame's -z when the tip is at its origin).
  Eigen::Vector3d pointing_image = -Eigen::Vector3d::UnitZ();
};

/// The tool's pose in the frame, or nullptr when the frame does not list it.
[[nodiscard]] const ToolPose* find_tool(const TrackingFrame& frame, const FrameId& tool);

/// Fills a located view's image fields (T_image_pointer, tip_image, pointing_image) from its
/// T_reference_pointer and the setup: for a registration learned after the view was located.
void place_in_image(PointerView& view, const PointerSetup& setup);

/// Where the pointer is, from the latest frame (nullopt: none yet), judged at `now`.
[[nodiscard]] PointerView locate_pointer(const std::optional<TrackingFrame>& latest, Clock::time_point now, const PointerSetup& setup);

struct PointGuidance {
  double distance_mm = 0;
  Eigen::Vector3d tip_to_target = Eigen::Vector3d::Zero();  ///< image LPS
};
[[nodiscard]] PointGuidance guide_to_point(const Eigen::Vector3d& tip, const Eigen::Vector3d& target);

struct TrajectoryGuidance {
  double distance_to_target_mm = 0;
  /// Along the path from entry to target: how much further the tip has to go (negative: past it).
  double depth_to_target_mm = 0;
  double lateral_mm = 0;  ///< the tip's distance from the path's line
  double angle_rad = 0;   ///< between the pointing direction and the path (0: aligned, pi: backwards)
  Eigen::Vector3d tip_to_line = Eigen::Vector3d::Zero();  ///< from the tip to the closest point of the line
};
/// The path must have length (entry != target); a zero-length path is the point guidance's job and
/// gives depth = lateral = 0, angle = 0.
[[nodiscard]] TrajectoryGuidance guide_along(const Eigen::Vector3d& tip, const Eigen::Vector3d& pointing, const Eigen::Vector3d& entry,
                                             const Eigen::Vector3d& target);

}  // namespace ignav::navigation
