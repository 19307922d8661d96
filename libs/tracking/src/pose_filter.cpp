// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/pose_filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "ignav/core/rigid.hpp"

namespace ignav::tracking {
namespace {

/// Weight of the new sample in an exponential smoother of the given cutoff.
double alpha(double cutoff_hz, double dt_s) {
  const double tau = 1.0 / (2.0 * std::numbers::pi * cutoff_hz);
  return 1.0 / (1.0 + tau / dt_s);
}

}  // namespace

Result<void> validate(const OneEuroOptions& o) {
  const bool ok = std::isfinite(o.min_cutoff_hz) && o.min_cutoff_hz > 0 && std::isfinite(o.derivative_cutoff_hz) &&
                  o.derivative_cutoff_hz > 0 && std::isfinite(o.beta_per_mm) && o.beta_per_mm >= 0 &&
                  std::isfinite(o.beta_per_rad) && o.beta_per_rad >= 0;
  if (!ok) {
    return fail(Errc::invalid_argument,
                fmt::format("one-euro filter: min cutoff {} Hz and derivative cutoff {} Hz must be positive, betas {} and {} "
                            "non-negative",
                            o.min_cutoff_hz, o.derivative_cutoff_hz, o.beta_per_mm, o.beta_per_rad));
  }
  return {};
}

double filter_lag_s(const OneEuroOptions& o, double speed_mm_s) {
  return 1.0 / (2.0 * std::numbers::pi * (o.min_cutoff_hz + o.beta_per_mm * std::abs(speed_mm_s)));
}

Rigid3 PoseFilter::update(const Rigid3& T, Clock::time_point stamp) {
  if (!last_ || stamp <= last_->stamp) {
    last_ = State{T, T, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), stamp};
    return T;
  }
  const double dt = std::chrono::duration<double>(stamp - last_->stamp).count();
  State next;
  next.stamp = stamp;
  next.T_raw = T;
  // The speeds of translation and rotation, each smoothed, and a cutoff that grows with each.
  const Eigen::Vector3d raw_v = (T.translation() - last_->T_raw.translation()) / dt;
  const double ad = alpha(options_.derivative_cutoff_hz, dt);
  next.velocity_mm_s = last_->velocity_mm_s + ad * (raw_v - last_->velocity_mm_s);
  const double at = alpha(options_.min_cutoff_hz + options_.beta_per_mm * next.velocity_mm_s.norm(), dt);
  const Eigen::Vector3d raw_w = so3_log(last_->T_raw.linear().transpose() * T.linear()) / dt;
  next.angular_velocity_rad_s = last_->angular_velocity_rad_s + ad * (raw_w - last_->angular_velocity_rad_s);
  const double ar = alpha(options_.min_cutoff_hz + options_.beta_per_rad * next.angular_velocity_rad_s.norm(), dt);
  // One weight for the whole pose, along the screw from the last filtered pose to the measurement.
  const double a = std::max(at, ar);
  next.T = compose(last_->T, se3_exp(a * se3_log(compose(invert(last_->T), T))));
  last_ = next;
  return next.T;
}

}  // namespace ignav::tracking
