// SPDX-License-Identifier: BSD-3-Clause
// A virtual keyboard: a tracked panel with hot spots, where resting the pointer's tip on a hot spot
// for a while triggers its action (next fiducial, start a calibration, change the view) without
// touching a computer in the sterile field. Each touch fires once; the tip must be seen off the hot
// spot before it can fire again, so a pointer resting on a key fires it once however often the
// camera loses it. The hold is registration::HoldDetector's, as a fiducial touch's is: a few frames
// without the tip keep it going, a longer absence (or a stalled tracker) starts it again.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/stamped.hpp"
#include "ignav/registration/dwell.hpp"

namespace ignav::navigation {

struct Hotspot {
  std::string name;
  std::string action;
  Eigen::Vector3d p_panel = Eigen::Vector3d::Zero();  ///< in the panel's frame, mm
  double radius_mm = 10.0;
};

struct KeyboardState {
  std::optional<std::size_t> touching;  ///< the hot spot under the tip
  double progress = 0.0;                ///< of its hold, 0..1 (1 once fired, until the tip leaves)
};

class VirtualKeyboard {
 public:
  /// invalid_argument for no hot spots, a non-positive radius or hold, or hot spots that overlap
  /// (the tip could rest on two at once).
  [[nodiscard]] static Result<VirtualKeyboard> create(std::vector<Hotspot> hotspots, std::chrono::duration<double> hold = std::chrono::seconds(1));

  /// The tip in the panel's frame (nullopt when the pointer or the panel is not seen). Returns the
  /// index of the hot spot that fires with this sample.
  std::optional<std::size_t> observe(const std::optional<Eigen::Vector3d>& p_panel_tip, Clock::time_point t);
  [[nodiscard]] KeyboardState state() const;
  [[nodiscard]] const std::vector<Hotspot>& hotspots() const { return hotspots_; }

 private:
  VirtualKeyboard(std::vector<Hotspot> hotspots, std::chrono::duration<double> hold);
  std::vector<Hotspot> hotspots_;
  /// Fed the centre of the hot spot under the tip: a hold on a key is the tip staying on it.
  registration::HoldDetector hold_;
  std::optional<std::size_t> touching_;  ///< the hot spot the tip was last seen on
  bool seen_ = false;                    ///< the latest frame saw the tip
};

/// T_x_panel, T_x_pointer: the panel and the pointer in one frame (the tracker's or the
/// reference's); the tip in the pointer's frame. The tip in the panel's frame.
[[nodiscard]] Eigen::Vector3d tip_in_panel(const Rigid3& T_x_panel, const Rigid3& T_x_pointer, const Eigen::Vector3d& p_pointer_tip);

}  // namespace ignav::navigation
