// SPDX-License-Identifier: BSD-3-Clause
// The guided workflows of a navigation session, as the page drives them: pivot-calibrate the
// pointer, register the image by touching the planned fiducials (or by tracing the surface), and
// check the accuracy on a known point. The session is fed the pointer's pose against the
// reference, frame by frame, and is told what the user asked for; it collects, runs the real
// estimators, and says what it has, what it refused and why. What it learns (the tip, the
// registration) is handed to the caller, who decides when to show anything in the image.
//
// Thread-safe: frames come from the tracking thread, commands from the page, the status goes out
// from the view loop. Go-ICP runs on a thread of its own and can be cancelled.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "ignav/calibration/pivot.hpp"
#include "ignav/core/frames.hpp"
#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/stamped.hpp"
#include "ignav/registration/dwell.hpp"
#include "ignav/registration/go_icp.hpp"

namespace ignav::navigation {

enum class Step { none, pivot, registration, surface, accuracy };
enum class StepState { pending, running, computing, done, refused };
[[nodiscard]] std::string_view to_string(Step s) noexcept;
[[nodiscard]] std::string_view to_string(StepState s) noexcept;

struct PivotStatus {
  StepState state = StepState::pending;
  std::size_t poses = 0;
  double rotation_span_deg = 0.0;  ///< covered so far
  double seconds = 0.0;            ///< collecting
  std::optional<calibration::PivotCalibration> result;
  std::string message;  ///< why it was refused, or what to do
};

struct FiducialCapture {
  std::string label;
  std::optional<Eigen::Vector3d> p_reference;  ///< the touch, in the reference frame
  double rms_spread_mm = 0.0;                  ///< of the touch's samples
  double residual_mm = 0.0;                    ///< after registration (3 or more touches)
};

struct TargetError {
  std::string label;
  double predicted_tre_mm = 0.0;  ///< Fitzpatrick, West and Maurer, for the FLE estimated from the FRE
};

struct RegistrationStatus {
  StepState state = StepState::pending;
  std::size_t current = 0;  ///< the fiducial to touch next
  double hold_progress = 0.0;
  std::vector<FiducialCapture> fiducials;
  std::optional<double> fre_mm;
  double fle_estimate_mm = 0.0;
  std::vector<TargetError> targets;
  std::vector<std::string> warnings;
  std::size_t rejected_touches = 0;  ///< touches that did not fit the others (on the wrong point)
  std::string message;
};

struct SurfaceStatus {
  StepState state = StepState::pending;
  bool model_available = false;
  std::size_t samples = 0;          ///< tip positions traced
  std::size_t points = 0;           ///< left after thinning to the spacing
  std::optional<double> coverage;   ///< traced area / model area
  double min_coverage = 0.28;
  double search_progress = 0.0;     ///< Go-ICP: the fraction of rotation space settled
  /// A Go-ICP thread is still running: true while computing, and after a cancel until the search
  /// has noticed it and stopped (its result is then dropped).
  bool search_running = false;
  std::optional<registration::GoIcpResult> result;
  std::string message;
};

struct AccuracyCheck {
  std::string label;
  Eigen::Vector3d error_lps = Eigen::Vector3d::Zero();  ///< tip in the image minus the known point
  double error_mm = 0.0;
};

struct AccuracyStatus {
  StepState state = StepState::pending;
  std::string label;  ///< the point being touched
  double hold_progress = 0.0;
  std::vector<AccuracyCheck> checks;  ///< every check so far, newest last
  std::string message;
};

struct WorkflowStatus {
  Step active = Step::none;
  bool tip_known = false;
  bool registered = false;
  std::string registered_by;  ///< "paired points", "surface", or "given"
  std::optional<Eigen::Vector3d> p_pointer_tip;
  std::optional<Rigid3> T_image_reference;
  PivotStatus pivot;
  RegistrationStatus registration;
  SurfaceStatus surface;
  AccuracyStatus accuracy;
};

struct WorkflowOptions {
  calibration::PivotOptions pivot;
  double max_pivot_rms_mm = 2.0;   ///< a pivot fit worse than this is refused (the tip slipped)
  registration::HoldOptions dwell;  ///< how a fiducial or accuracy touch is held
  /// A touch whose distances to the touches made already differ from the plan's by more than
  /// this was on another point, and is refused.
  double max_touch_mismatch_mm = 5.0;
  /// The FLE the predicted TRE assumes at least (with 3 touches the FRE gives no estimate): the
  /// tracker's own localisation error.
  double min_fle_mm = 0.1;
  double trace_spacing_mm = 2.0;   ///< the tracing is thinned so that no two points are closer
  double min_coverage = 0.28;      ///< the touch-based registration study's gate
  std::size_t min_trace_points = 30;
  double accuracy_capture_mm = 15.0;  ///< the accuracy check takes a hold this close to its point
  /// The surface search's options. Its progress callback, if set, is called on the search's thread
  /// as well as the workflow's own (which stops the search on cancel); returning false stops it too.
  registration::GoIcpOptions go_icp;
};

/// What the session learned, for the caller to apply.
struct WorkflowCallbacks {
  std::function<void(const Eigen::Vector3d& p_pointer_tip)> on_tip;
  /// nullopt: the registration no longer holds (the tip was calibrated again).
  std::function<void(const std::optional<Rigid3>& T_image_reference)> on_registration;
};

/// The surface to register to (the CT's isosurface, in image space) and its distance field.
struct SurfaceTarget {
  std::shared_ptr<const registration::SurfaceModel> model;
  std::shared_ptr<const registration::DistanceField> field;
};

class Workflow {
 public:
  /// The plan's fiducials (registration) and the points an accuracy check may touch (target_points).
  /// tip / T_image_reference: what is known already (from files), or nullopt.
  Workflow(std::vector<PlanPoint> fiducials, std::vector<PlanPoint> targets, std::optional<Eigen::Vector3d> tip,
           std::optional<Rigid3> T_image_reference, WorkflowOptions options = {}, WorkflowCallbacks callbacks = {});
  ~Workflow();
  Workflow(const Workflow&) = delete;
  Workflow& operator=(const Workflow&) = delete;

  /// The surface for surface registration; it may arrive after the session started (it is built
  /// from the CT in the background).
  void set_surface(SurfaceTarget surface);
  /// The surface could not be made: surface registration says why when asked for.
  void set_surface_error(std::string why);

  /// From the tracking thread: the pointer against the reference, nullopt when either is not seen.
  void observe(const std::optional<Rigid3>& T_reference_pointer, Clock::time_point t);

  // What the user asked for. Each refuses, with the reason, what does not fit the session's state.
  Result<void> start_pivot();
  Result<void> finish_pivot();  ///< runs the calibration; refusal keeps the poses for a look
  /// Touch the planned fiducials in turn, from `first` (a redo of one fiducial: its label).
  Result<void> start_registration(const std::string& from_label = {});
  Result<void> skip_fiducial();
  Result<void> accept_registration();  ///< with 3 or more touches, before all are done
  Result<void> start_trace();
  Result<void> finish_trace();  ///< thin, check coverage, then Go-ICP on its own thread
  /// Touch a known point of the plan (a fiducial or a target, by label) and see the error.
  Result<void> start_accuracy(const std::string& label);
  /// Stops the step in progress (a running Go-ICP too).
  void cancel();

  [[nodiscard]] WorkflowStatus status() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ignav::navigation
