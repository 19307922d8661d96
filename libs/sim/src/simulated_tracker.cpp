// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/simulated_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "ignav/core/rigid.hpp"

namespace ignav::sim {
namespace {

/// A rotation taking +z to `axis` (the shaft direction), chosen without a twist.
Eigen::Matrix3d rotation_to(const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis.normalized()).toRotationMatrix();
}

/// The tool pose that puts tip p_tool_tip at p_tracker with the tool's orientation R.
Rigid3 pose_with_tip(const Eigen::Matrix3d& R_tracker_tool, const Eigen::Vector3d& p_tool_tip,
                     const Eigen::Vector3d& p_tracker) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = R_tracker_tool;
  T.translation() = p_tracker - R_tracker_tool * p_tool_tip;
  return T;
}

class PivotMotion final : public Motion {
 public:
  explicit PivotMotion(const PivotMotionOptions& o) : o_(o), R_axis_(rotation_to(o.axis_tracker)) {}
  Rigid3 T_tracker_tool(double t) const override {
    t = std::clamp(t, 0.0, o_.duration_s);
    const double phase = 2 * std::numbers::pi * t / o_.period_s;
    // The tilt breathes between 40% and 100% of the half angle so the cone is filled, not just traced.
    const double tilt = o_.cone_half_angle_rad * (0.7 + 0.3 * std::sin(0.37 * phase));
    const Eigen::Vector3d tilt_axis(std::cos(phase), std::sin(phase), 0.0);
    const Eigen::Matrix3d R = R_axis_ * so3_exp(tilt * tilt_axis) *
                              so3_exp(Eigen::Vector3d(0, 0, o_.spin_rad * std::sin(0.5 * phase)));
    return pose_with_tip(R, o_.p_tool_tip, o_.p_tracker_pivot);
  }
  double duration_s() const override { return o_.duration_s; }

 private:
  PivotMotionOptions o_;
  Eigen::Matrix3d R_axis_;
};

class TraceMotion final : public Motion {
 public:
  explicit TraceMotion(const TraceMotionOptions& o) : o_(o) {
    arc_.push_back(0.0);
    for (std::size_t i = 1; i < o.path_tracker.size(); ++i) {
      arc_.push_back(arc_.back() + (o.path_tracker[i] - o.path_tracker[i - 1]).norm());
    }
  }
  Rigid3 T_tracker_tool(double t) const override {
    const double s = std::clamp(t * o_.speed_mm_s, 0.0, arc_.back());
    const auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
    const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(it - arc_.begin()), arc_.size() - 1);
    const std::size_t a = i == 0 ? 0 : i - 1;
    const double len = arc_[i] - arc_[a];
    const double u = len > 0 ? (s - arc_[a]) / len : 0.0;
    const Eigen::Vector3d p = (1 - u) * o_.path_tracker[a] + u * o_.path_tracker[i];
    Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
    if (!o_.normals_tracker.empty()) n = ((1 - u) * o_.normals_tracker[a] + u * o_.normals_tracker[i]).normalized();
    const Eigen::Matrix3d R =
        rotation_to(n) * so3_exp(Eigen::Vector3d(o_.wobble_rad * std::sin(0.9 * t), o_.wobble_rad * std::cos(0.7 * t), 0.3 * std::sin(0.2 * t)));
    return pose_with_tip(R, o_.p_tool_tip, p);
  }
  double duration_s() const override { return arc_.back() / o_.speed_mm_s; }

 private:
  TraceMotionOptions o_;
  std::vector<double> arc_;
};

class DwellMotion final : public Motion {
 public:
  explicit DwellMotion(const DwellMotionOptions& o) : o_(o), R_(rotation_to(o.axis_tracker)) {
    std::mt19937 rng(o.seed);
    std::uniform_real_distribution<double> phase(0, 2 * std::numbers::pi);
    for (auto& p : phases_) p = phase(rng);
  }
  Rigid3 T_tracker_tool(double t) const override {
    const double segment = o_.dwell_s + o_.transit_s;
    t = std::clamp(t, 0.0, duration_s());
    const auto k = std::min(static_cast<std::size_t>(t / segment), o_.points_tracker.size() - 1);
    const double local = t - static_cast<double>(k) * segment;
    Eigen::Vector3d p = o_.points_tracker[k];
    if (local > o_.dwell_s && k + 1 < o_.points_tracker.size()) {
      // Lift off, travel and come down on the next point along a smooth arc.
      const double u = (local - o_.dwell_s) / o_.transit_s;
      const double smooth = u * u * (3 - 2 * u);
      p = (1 - smooth) * o_.points_tracker[k] + smooth * o_.points_tracker[k + 1] +
          20.0 * std::sin(std::numbers::pi * u) * o_.axis_tracker.normalized();
    } else {
      // Tremor: a few incommensurate sines, RMS tremor_mm per axis.
      const double w = o_.tremor_mm * std::sqrt(2.0 / 3.0);
      p += w * Eigen::Vector3d(std::sin(7.1 * t + phases_[0]) + std::sin(11.3 * t + phases_[1]),
                               std::sin(8.3 * t + phases_[2]) + std::sin(13.7 * t + phases_[3]),
                               std::sin(6.7 * t + phases_[4]) + std::sin(12.9 * t + phases_[5])) / std::sqrt(2.0);
    }
    const Eigen::Matrix3d R = R_ * so3_exp(Eigen::Vector3d(0.05 * std::sin(0.5 * t), 0.05 * std::cos(0.4 * t), 0));
    return pose_with_tip(R, o_.p_tool_tip, p);
  }
  double duration_s() const override {
    return static_cast<double>(o_.points_tracker.size()) * (o_.dwell_s + o_.transit_s) - o_.transit_s;
  }

 private:
  DwellMotionOptions o_;
  Eigen::Matrix3d R_;
  std::array<double, 6> phases_{};
};

class FreeMotion final : public Motion {
 public:
  explicit FreeMotion(const FreeMotionOptions& o) : o_(o) {
    std::mt19937 rng(o.seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (auto& f : frequencies_) f = 0.05 + 0.3 * u(rng);
    for (auto& p : phases_) p = 2 * std::numbers::pi * u(rng);
  }
  Rigid3 T_tracker_tool(double t) const override {
    Vector6d xi;
    for (int d = 0; d < 6; ++d) {
      const double a = std::sin(2 * std::numbers::pi * frequencies_[static_cast<std::size_t>(d)] * t + phases_[static_cast<std::size_t>(d)]);
      const double b = std::sin(2 * std::numbers::pi * 1.7 * frequencies_[static_cast<std::size_t>(d)] * t + phases_[static_cast<std::size_t>(d + 6)]);
      xi(d) = 0.5 * (a + b) * (d < 3 ? o_.radius_mm / std::sqrt(3.0) : o_.max_angle_rad / std::sqrt(3.0));
    }
    Rigid3 T = o_.centre;
    T.translation() += xi.head<3>();
    T.linear() = o_.centre.linear() * so3_exp(xi.tail<3>());
    return T;
  }
  double duration_s() const override { return o_.duration_s; }

 private:
  FreeMotionOptions o_;
  std::array<double, 6> frequencies_{};
  std::array<double, 12> phases_{};
};

class StaticMotion final : public Motion {
 public:
  StaticMotion(const Rigid3& T, double duration) : T_(T), duration_(duration) {}
  Rigid3 T_tracker_tool(double) const override { return T_; }
  double duration_s() const override { return duration_; }

 private:
  Rigid3 T_;
  double duration_;
};

bool inside(const WorkingVolume& w, const Eigen::Vector3d& p) {
  if (p.z() < w.near_mm || p.z() > w.far_mm) return false;
  return std::atan2(std::hypot(p.x(), p.y()), p.z()) <= w.half_angle_rad;
}

}  // namespace

std::unique_ptr<Motion> pivot_motion(const PivotMotionOptions& options) { return std::make_unique<PivotMotion>(options); }

Result<std::unique_ptr<Motion>> trace_motion(const TraceMotionOptions& options) {
  if (options.path_tracker.size() < 2) {
    return fail(Errc::invalid_argument, fmt::format("a traced path needs at least 2 points, got {}", options.path_tracker.size()));
  }
  if (!options.normals_tracker.empty() && options.normals_tracker.size() != options.path_tracker.size()) {
    return fail(Errc::invalid_argument, fmt::format("{} normals for {} path points", options.normals_tracker.size(),
                                                    options.path_tracker.size()));
  }
  if (!(options.speed_mm_s > 0)) return fail(Errc::invalid_argument, fmt::format("speed {} mm/s must be > 0", options.speed_mm_s));
  return std::unique_ptr<Motion>(std::make_unique<TraceMotion>(options));
}

Result<std::unique_ptr<Motion>> dwell_motion(const DwellMotionOptions& options) {
  if (options.points_tracker.empty()) return fail(Errc::invalid_argument, "dwelling needs at least one point");
  if (!(options.dwell_s > 0) || !(options.transit_s > 0)) {
    return fail(Errc::invalid_argument, fmt::format("dwell {} s and transit {} s must be > 0", options.dwell_s, options.transit_s));
  }
  return std::unique_ptr<Motion>(std::make_unique<DwellMotion>(options));
}

std::unique_ptr<Motion> free_motion(const FreeMotionOptions& options) { return std::make_unique<FreeMotion>(options); }

std::unique_ptr<Motion> static_motion(const Rigid3& T_tracker_tool, double duration_s) {
  return std::make_unique<StaticMotion>(T_tracker_tool, duration_s);
}

Result<SimulatedTracker> SimulatedTracker::create(std::vector<SimulatedTool> tools, const SimulatedTrackerOptions& o,
                                                  Clock::time_point start) {
  if (tools.empty()) return fail(Errc::invalid_argument, "a simulated tracker needs at least one tool");
  for (const SimulatedTool& t : tools) {
    if (!t.motion) return fail(Errc::invalid_argument, fmt::format("tool '{}' has no motion", t.name.name));
    if (t.p_tool_markers.size() < 3) {
      return fail(Errc::invalid_argument,
                  fmt::format("tool '{}' has {} markers; a rigid fit needs at least 3", t.name.name, t.p_tool_markers.size()));
    }
    Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(t.p_tool_markers.size()));
    for (std::size_t i = 0; i < t.p_tool_markers.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = t.p_tool_markers[i];
    const Eigen::Matrix3Xd centred = m.colwise() - m.rowwise().mean();
    const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(centred);
    if (svd.singularValues()(1) < 1.0) {
      return fail(Errc::invalid_argument, fmt::format("tool '{}' markers are (nearly) collinear", t.name.name));
    }
  }
  if (!(o.rate_hz > 0) || !std::isfinite(o.rate_hz)) return fail(Errc::invalid_argument, fmt::format("rate {} Hz must be > 0", o.rate_hz));
  if (!o.fle.sigma_mm.allFinite() || (o.fle.sigma_mm.array() < 0).any()) {
    return fail(Errc::invalid_argument, "FLE sigmas must be finite and >= 0");
  }
  if (!(o.dropout_probability >= 0 && o.dropout_probability <= 1) || !(o.dropout_mean_frames >= 1)) {
    return fail(Errc::invalid_argument, fmt::format("dropout probability {} must be in [0, 1] and mean length {} >= 1",
                                                    o.dropout_probability, o.dropout_mean_frames));
  }
  if (o.latency.count() < 0 || o.jitter.count() < 0) return fail(Errc::invalid_argument, "latency and jitter must be >= 0");
  return SimulatedTracker(std::move(tools), o, start);
}

SimulatedTracker::SimulatedTracker(std::vector<SimulatedTool> tools, const SimulatedTrackerOptions& options,
                                   Clock::time_point start)
    : tools_(std::move(tools)), options_(options), start_(start), rng_(options.seed), dropout_left_(tools_.size(), 0) {}

double SimulatedTracker::duration_s() const {
  double d = 0;
  for (const auto& t : tools_) d = std::max(d, t.motion->duration_s());
  return d;
}

SimulatedFrame SimulatedTracker::next() {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double period = 1.0 / options_.rate_hz;
  const double jitter_s = std::chrono::duration<double>(options_.jitter).count();
  // Frame times: nominal grid plus jitter, kept strictly increasing as a real clock is.
  double t = static_cast<double>(index_) * period + jitter_s * normal(rng_);
  t = std::max({t, last_time_s_ + 1e-6, 0.0});
  last_time_s_ = t;
  ++index_;

  SimulatedFrame out;
  out.t_measured_s = t;
  out.t_emitted_s = t + std::chrono::duration<double>(options_.latency).count();
  out.measured.stamp = start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t));
  out.measured.tracker = options_.tracker;
  for (std::size_t k = 0; k < tools_.size(); ++k) {
    const SimulatedTool& tool = tools_[k];
    const Rigid3 T_true = tool.motion->T_tracker_tool(t);
    out.T_tracker_tool_true.push_back(T_true);
    ToolPose pose{tool.name, Rigid3::Identity(), ToolStatus::ok, 0.0};
    // Dropouts come in bursts (occlusion by a hand): geometric length with the configured mean.
    if (dropout_left_[k] == 0 && uniform(rng_) < options_.dropout_probability) {
      std::geometric_distribution<std::size_t> length(1.0 / options_.dropout_mean_frames);
      dropout_left_[k] = 1 + length(rng_);
    }
    // Measure every marker with FLE, then fit the tool's marker geometry to them.
    const auto n = static_cast<Eigen::Index>(tool.p_tool_markers.size());
    Eigen::Matrix3Xd model(3, n), measured(3, n);
    bool in_volume = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      model.col(i) = tool.p_tool_markers[static_cast<std::size_t>(i)];
      const Eigen::Vector3d p = T_true * model.col(i);
      if (options_.working_volume && !inside(*options_.working_volume, p)) in_volume = false;
      measured.col(i) = p + options_.fle.sigma_mm.cwiseProduct(Eigen::Vector3d(normal(rng_), normal(rng_), normal(rng_)));
    }
    if (dropout_left_[k] > 0) {
      --dropout_left_[k];
      pose.status = ToolStatus::missing;
    } else if (!in_volume) {
      pose.status = ToolStatus::out_of_view;
    } else {
      const Eigen::Matrix4d fit = Eigen::umeyama(model, measured, /*with_scaling=*/false);
      pose.T_tracker_tool.matrix() = fit;
      const Eigen::Matrix3Xd residual = (fit.topLeftCorner<3, 3>() * model).colwise() + fit.topRightCorner<3, 1>() - measured;
      pose.quality_rms_mm = std::sqrt(residual.colwise().squaredNorm().mean());
    }
    out.measured.tools.push_back(pose);
  }
  return out;
}

}  // namespace ignav::sim
