// SPDX-License-Identifier: BSD-3-Clause
// The scripted session of `ignav navigate --demo`, on the simulated tracker: the pointer is pivoted
// in a divot, then held still on each planned fiducial in turn, then toured over the targets. The
// script watches the frames and, at the end of each phase, runs the real pivot calibration on the
// pivoting and the real dwell detection and paired-point registration on the touches. Until both
// have succeeded nothing is shown in the image.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "ignav/core/tracking_frame.hpp"
#include "ignav/navigation/guidance.hpp"
#include "ignav/sim/simulated_tracker.hpp"
#include "plan.hpp"

namespace ignav::cli {

/// The pointer's setup as the session learns it (calibration, then registration), shared by the
/// tracking thread, the view loop and the script.
class SharedSetup {
 public:
  SharedSetup(navigation::PointerSetup setup, bool ready) : setup_(std::move(setup)), ready_(ready) {}
  [[nodiscard]] std::pair<navigation::PointerSetup, bool> get() const {
    std::lock_guard lock(mutex_);
    return {setup_, ready_};
  }
  void set_tip(const Eigen::Vector3d& p) {
    std::lock_guard lock(mutex_);
    setup_.p_pointer_tip = p;
  }
  void set_registration(const Rigid3& T_image_reference) {
    std::lock_guard lock(mutex_);
    setup_.T_image_reference = T_image_reference;
    ready_ = true;
  }

 private:
  mutable std::mutex mutex_;
  navigation::PointerSetup setup_;
  bool ready_;
};

struct DemoTimeline {
  double pivot_s = 8.0;         ///< pivoting from t = 0
  double registration_end_s = 0;  ///< the touches end here (set by the motion's builder)
};

/// The simulated pointer's whole session as one motion, and when its phases end.
struct DemoMotion {
  std::shared_ptr<const sim::Motion> motion;
  DemoTimeline timeline;
};
/// The motion played again and again from its start (a tour that never ends).
[[nodiscard]] std::shared_ptr<const sim::Motion> looped(std::shared_ptr<const sim::Motion> motion);

/// T_tracker_image places the CT in the tracker; the fiducials and targets come from the plan.
[[nodiscard]] Result<DemoMotion> demo_motion(const Plan& plan, const Rigid3& T_tracker_image, const Eigen::Vector3d& p_tool_tip);

class DemoScript {
 public:
  /// truth_T_image_reference: the simulation's ground truth, used only to report the true error.
  DemoScript(Plan plan, DemoTimeline timeline, std::shared_ptr<SharedSetup> setup, Rigid3 truth_T_image_reference,
             Eigen::Vector3d truth_tip);
  /// From the tracking thread, every frame, with the time since the session started.
  void observe(const TrackingFrame& frame, double t_s);
  /// What the page shows: the steps, their state and their numbers.
  [[nodiscard]] nlohmann::json status() const;

 private:
  void finish_pivot();
  void finish_registration();

  Plan plan_;
  DemoTimeline timeline_;
  std::shared_ptr<SharedSetup> setup_;
  Rigid3 truth_T_image_reference_;
  Eigen::Vector3d truth_tip_;
  mutable std::mutex mutex_;
  std::vector<Rigid3> pivot_poses_;          ///< T_reference_pointer while pivoting
  std::vector<Rigid3> touch_poses_;          ///< T_reference_pointer while touching
  std::vector<double> touch_times_;
  enum class Phase { pivot, registration, navigation, failed } phase_ = Phase::pivot;
  nlohmann::json pivot_;
  nlohmann::json registration_;
  std::string failure_;
};

}  // namespace ignav::cli
