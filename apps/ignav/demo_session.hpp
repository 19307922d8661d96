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
#include "ignav/navigation/workflow.hpp"
#include "ignav/sim/motions.hpp"
#include "ignav/sim/simulated_tracker.hpp"
#include "plan.hpp"

namespace ignav::cli {

/// The pointer's setup as the session learns it (calibration, then registration), shared by the
/// tracking thread, the view loop and the script.
class SharedSetup {
 public:
  SharedSetup(navigation::PointerSetup setup, bool tip_known, bool registered)
      : setup_(std::move(setup)), tip_known_(tip_known), registered_(registered) {}
  /// The setup, and whether it is ready: the tip calibrated and the image registered.
  [[nodiscard]] std::pair<navigation::PointerSetup, bool> get() const {
    std::lock_guard lock(mutex_);
    return {setup_, tip_known_ && registered_};
  }
  [[nodiscard]] bool tip_known() const {
    std::lock_guard lock(mutex_);
    return tip_known_;
  }
  [[nodiscard]] bool registered() const {
    std::lock_guard lock(mutex_);
    return registered_;
  }
  void set_tip(const Eigen::Vector3d& p) {
    std::lock_guard lock(mutex_);
    setup_.p_pointer_tip = p;
    tip_known_ = true;
  }
  /// nullopt: no longer registered (nothing is shown in the image until it is again).
  void set_registration(const std::optional<Rigid3>& T_image_reference) {
    std::lock_guard lock(mutex_);
    setup_.T_image_reference = T_image_reference.value_or(Rigid3::Identity());
    registered_ = T_image_reference.has_value();
  }

 private:
  mutable std::mutex mutex_;
  navigation::PointerSetup setup_;
  bool tip_known_;
  bool registered_;
};

struct DemoTimeline {
  double pivot_s = 8.0;         ///< pivoting from t = 0
  double registration_end_s = 0;  ///< the touches end here (set by the motion's builder)
};

/// The simulated pointer's whole session as one motion, and when its phases end (from the start).
struct DemoMotion {
  std::shared_ptr<const sim::Motion> motion;  ///< the gate, below
  std::shared_ptr<sim::HeldMotion> gate;
  DemoTimeline timeline;
};
/// T_tracker_image places the CT in the tracker; the fiducials and targets come from the plan.
[[nodiscard]] Result<DemoMotion> demo_motion(const Plan& plan, const Rigid3& T_tracker_image, const Eigen::Vector3d& p_tool_tip);

/// Drives the session's guided workflows as a user would, at the times the simulated pointer does
/// each thing: pivot calibration while it pivots, then the fiducial touches (captured by the
/// workflow's own dwell trigger), then an accuracy check on the first target. It reports the
/// truth beside what the workflows measured.
class DemoScript {
 public:
  /// truth_T_image_reference, truth_tip: the simulation's ground truth, used only to report the true error.
  /// gate: the pointer's motion, started with the script (see begin()).
  DemoScript(Plan plan, DemoTimeline timeline, std::shared_ptr<sim::HeldMotion> gate, std::shared_ptr<navigation::Workflow> workflow,
             Rigid3 truth_T_image_reference, Eigen::Vector3d truth_tip);
  /// Starts the session (the pointer's motion and the script); idempotent. Until then the pointer
  /// rests at its first pose and the script waits.
  void begin();
  /// From the tracking thread, with the frame's session time, before the workflow takes the frame
  /// in: a step ended at this time (the pivot) must not take in the frame that ended it, which a
  /// late camera may deliver from the next part of the motion.
  void observe(double t_s);
  /// The script's phase and the true errors of what the workflows learned.
  [[nodiscard]] nlohmann::json status() const;
  /// One line of what the session measured, against the truth (printed when the demo ends).
  [[nodiscard]] std::string summary() const;
  /// The webcam demo's first step, shown with the others.
  void set_camera_calibration(nlohmann::json report) {
    std::lock_guard lock(mutex_);
    camera_ = std::move(report);
  }

 private:
  Plan plan_;
  DemoTimeline timeline_;
  std::shared_ptr<sim::HeldMotion> gate_;
  std::shared_ptr<navigation::Workflow> workflow_;
  bool begun_ = false;
  std::optional<double> t0_;  ///< the session's time when the script began
  Rigid3 truth_T_image_reference_;
  Eigen::Vector3d truth_tip_;
  mutable std::mutex mutex_;
  enum class Phase { start, pivot, registration, navigation, failed } phase_ = Phase::start;
  std::string failure_;
  nlohmann::json camera_;
};

}  // namespace ignav::cli
