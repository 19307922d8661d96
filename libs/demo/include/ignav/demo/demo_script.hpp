// SPDX-License-Identifier: BSD-3-Clause
// The scripted session of `ignav navigate --demo`: the simulated pointer is pivoted in a divot,
// then held still on each planned fiducial in turn, then toured over the targets. The script
// watches the frames and, at the end of each phase, drives the session's real workflows as a user
// would: the pivot calibration on the pivoting, the fiducial touches (captured by the workflow's
// own dwell trigger) and paired-point registration, then an accuracy check on the first target.
// It reports the simulation's truth beside what the workflows measured. Until the tip is calibrated
// and the image registered, nothing is shown in the image.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/navigation/session.hpp"
#include "ignav/navigation/workflow.hpp"
#include "ignav/sim/motions.hpp"

namespace ignav::demo {

struct DemoTimeline {
  double pivot_s = 8.0;           ///< pivoting from t = 0
  double registration_end_s = 0;  ///< the touches end here (set by the motion's builder)
};

/// The simulated pointer's whole session as one motion, and when its phases end (from the start).
struct DemoMotion {
  std::shared_ptr<const sim::Motion> motion;  ///< the gate, below
  std::shared_ptr<sim::HeldMotion> gate;      ///< held at its first pose until the script begins
  DemoTimeline timeline;
};
/// T_tracker_image places the CT in the tracker; the fiducials (3 or more) and targets come from the plan.
[[nodiscard]] Result<DemoMotion> demo_motion(const Plan& plan, const Rigid3& T_tracker_image, const Eigen::Vector3d& p_tool_tip);

/// What a script needs besides the session's workflow: its motion's gate and timeline, and the
/// simulation's truth (used only to report the true errors).
struct ScriptSetup {
  DemoTimeline timeline;
  std::shared_ptr<sim::HeldMotion> gate;
  Rigid3 truth_T_image_reference = Rigid3::Identity();
  Eigen::Vector3d truth_tip = Eigen::Vector3d::Zero();
  std::optional<navigation::ScriptStatus::CameraCheck> camera;  ///< the webcam demo's first step
};

class DemoScript final : public navigation::SessionScript {
 public:
  DemoScript(Plan plan, ScriptSetup setup, std::shared_ptr<navigation::Workflow> workflow);
  /// Starts the pointer's motion and the script; idempotent. Until then the pointer rests at its
  /// first pose and the script waits.
  void begin() override;
  void before_frame(double t_s) override;
  [[nodiscard]] navigation::ScriptStatus status() const override;
  /// One line of what the session measured, against the truth (printed when the demo ends).
  [[nodiscard]] std::string summary() const;

 private:
  Plan plan_;
  ScriptSetup setup_;
  std::shared_ptr<navigation::Workflow> workflow_;
  mutable std::mutex mutex_;
  bool begun_ = false;
  std::optional<double> t0_;  ///< the session's time when the script began
  enum class Phase { start, pivot, registration, navigation, failed } phase_ = Phase::start;
  std::string failure_;
};

}  // namespace ignav::demo
