// SPDX-License-Identifier: BSD-3-Clause
// A simulated optical tracker: scripted tool motions, measured the way a marker-based tracker
// measures them (noisy marker positions -> a rigid fit per tool), with dropouts, a working volume,
// latency and frame-time jitter. Every frame comes with its ground truth.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/tracking_frame.hpp"

namespace ignav::sim {

/// A scripted tool trajectory: the true pose of the tool in the tracker frame at time t (s).
class Motion {
 public:
  virtual ~Motion() = default;
  [[nodiscard]] virtual Rigid3 T_tracker_tool(double t_s) const = 0;
  [[nodiscard]] virtual double duration_s() const = 0;
};

/// Pivoting: the tip p_tool_tip stays on p_tracker_pivot while the shaft sweeps a cone about
/// `axis_tracker` (the shaft direction from tip to tool origin) with the given half angle, turning
/// about its own axis too (what a hand does). One sweep per period.
struct PivotMotionOptions {
  Eigen::Vector3d p_tracker_pivot{0, 0, -1000};
  Eigen::Vector3d p_tool_tip{0, 0, -150};  ///< tip in the tool frame (tool origin 150 mm up the shaft)
  Eigen::Vector3d axis_tracker{0, 0, 1};   ///< mean shaft direction, tip -> tool origin
  double cone_half_angle_rad = 0.45;
  double spin_rad = 0.6;                   ///< twist about the shaft over a sweep
  double period_s = 4.0;
  double duration_s = 20.0;
};
[[nodiscard]] std::unique_ptr<Motion> pivot_motion(const PivotMotionOptions& options);

/// Touching a surface: the tip follows a polyline (tracker frame) at constant speed, the shaft
/// leaning back along each point's normal with a slow wobble.
struct TraceMotionOptions {
  std::vector<Eigen::Vector3d> path_tracker;     ///< at least two points
  std::vector<Eigen::Vector3d> normals_tracker;  ///< one per point, or empty for +z
  Eigen::Vector3d p_tool_tip{0, 0, -150};
  double speed_mm_s = 20.0;
  double wobble_rad = 0.2;
};
[[nodiscard]] Result<std::unique_ptr<Motion>> trace_motion(const TraceMotionOptions& options);

/// Digitizing points: move to each point, hold still (with hand tremor) for dwell_s, move on.
struct DwellMotionOptions {
  std::vector<Eigen::Vector3d> points_tracker;  ///< at least one
  Eigen::Vector3d p_tool_tip{0, 0, -150};
  Eigen::Vector3d axis_tracker{0, 0, 1};
  double dwell_s = 2.0;
  double transit_s = 1.5;
  double tremor_mm = 0.15;  ///< RMS tip tremor while dwelling
  std::uint32_t seed = 1;
};
[[nodiscard]] Result<std::unique_ptr<Motion>> dwell_motion(const DwellMotionOptions& options);

/// Free hand motion: smooth pseudo-random translation within radius_mm of centre and rotation
/// within max_angle_rad of `orientation` (sums of incommensurate sines, so it never repeats).
struct FreeMotionOptions {
  Rigid3 centre = Rigid3::Identity();
  double radius_mm = 80.0;
  double max_angle_rad = 0.5;
  double duration_s = 30.0;
  std::uint32_t seed = 1;
};
[[nodiscard]] std::unique_ptr<Motion> free_motion(const FreeMotionOptions& options);

/// A tool that does not move (a reference frame clamped to the phantom).
[[nodiscard]] std::unique_ptr<Motion> static_motion(const Rigid3& T_tracker_tool, double duration_s);

/// Fiducial localization error of the tracker: Gaussian on every marker position, per axis of the
/// tracker frame (anisotropic: optical trackers are worse along their viewing axis, z).
struct FleModel {
  Eigen::Vector3d sigma_mm{0.1, 0.1, 0.25};
  [[nodiscard]] static FleModel isotropic(double sigma_mm) { return FleModel{Eigen::Vector3d::Constant(sigma_mm)}; }
};

struct SimulatedTool {
  FrameId name;
  std::vector<Eigen::Vector3d> p_tool_markers;  ///< marker (sphere or corner) positions in the tool frame
  std::shared_ptr<const Motion> motion;
};

/// The working volume: a cone in front of the tracker (along +z), between near and far.
struct WorkingVolume {
  double near_mm = 500.0;
  double far_mm = 3000.0;
  double half_angle_rad = 0.55;
};

struct SimulatedTrackerOptions {
  FrameId tracker{"Tracker"};
  double rate_hz = 60.0;
  FleModel fle;
  double dropout_probability = 0.0;  ///< per tool per frame, chance that a dropout starts
  double dropout_mean_frames = 5.0;  ///< dropouts last a geometric number of frames with this mean
  std::optional<WorkingVolume> working_volume;
  std::chrono::microseconds latency{0};  ///< measurement is this much older than when it is emitted
  std::chrono::microseconds jitter{0};   ///< Gaussian sigma on the frame times
  std::uint32_t seed = 1;
};

/// One emitted frame: what the tracker reports, and the ground truth behind it.
struct SimulatedFrame {
  TrackingFrame measured;                 ///< stamp = measurement time (start + t_measured)
  std::vector<Rigid3> T_tracker_tool_true;  ///< per tool, at the measurement time
  double t_measured_s = 0.0;              ///< since start
  double t_emitted_s = 0.0;               ///< since start: measurement time + latency
};

class SimulatedTracker {
 public:
  /// invalid_argument for no tools, a tool with fewer than 3 markers or collinear ones, a missing
  /// motion, a rate <= 0, negative sigmas or probabilities outside [0, 1].
  [[nodiscard]] static Result<SimulatedTracker> create(std::vector<SimulatedTool> tools,
                                                       const SimulatedTrackerOptions& options,
                                                       Clock::time_point start = Clock::time_point{});

  /// The next frame in time order; frames keep coming after the motions end (they hold their last pose).
  [[nodiscard]] SimulatedFrame next();
  /// The longest motion's duration.
  [[nodiscard]] double duration_s() const;
  [[nodiscard]] std::size_t frames_emitted() const { return index_; }
  [[nodiscard]] const std::vector<SimulatedTool>& tools() const { return tools_; }

 private:
  SimulatedTracker(std::vector<SimulatedTool> tools, const SimulatedTrackerOptions& options, Clock::time_point start);
  std::vector<SimulatedTool> tools_;
  SimulatedTrackerOptions options_;
  Clock::time_point start_;
  std::mt19937_64 rng_;
  std::vector<std::size_t> dropout_left_;
  std::size_t index_ = 0;
  double last_time_s_ = -1.0;
};

}  // namespace ignav::sim
