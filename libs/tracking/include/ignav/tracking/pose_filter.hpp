// SPDX-License-Identifier: BSD-3-Clause
// A temporal filter for tracked poses: the one-euro filter (Casiez, Roussel and Vogel, CHI 2012),
// an exponential smoother whose cutoff rises with speed, so that a still tool stops jittering and
// a moving one lags little.
//
// The pose is smoothed as one rigid motion: each step moves the last filtered pose a fraction of
// the way to the new measurement along the SE(3) geodesic between them (a screw motion), with one
// weight for translation and rotation, that of the faster of the two cutoffs. A point that stays
// still in the tracker frame, such as a pointer's tip pivoting in a divot or held on a fiducial,
// therefore stays still in the filtered poses too, however the frames are spaced. Filtering
// translation and rotation separately, each with its own cutoff, would make them lag by different
// amounts: the pointer's filtered tip would leave the divot by the rotation's lag times the shaft's
// length, and a pivot calibration on those poses would be off.
//
// Speeds come from successive measurements (not from the last filtered pose, as in the paper's
// reference code, which overstates the speed by the lag itself); so the lag it adds is exactly
// that of an exponential smoother at the current cutoff: for a tool
// moving steadily at speed v, lag = 1 / (2 pi (min_cutoff_hz + beta * v)). The filter is off by
// default in ignav; `filter_lag` gives the number for a speed, and docs/benchmarks.md the
// measured values.
#pragma once

#include <chrono>
#include <optional>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/stamped.hpp"

namespace ignav::tracking {

struct OneEuroOptions {
  double min_cutoff_hz = 1.0;       ///< cutoff when still: lower is smoother
  double beta_per_mm = 0.02;        ///< cutoff rise per mm/s of translation speed: higher lags less
  double beta_per_rad = 3.0;        ///< cutoff rise per rad/s of rotation speed
  double derivative_cutoff_hz = 1.0;  ///< smoothing of the speed estimate itself
};

/// invalid_argument unless every parameter is finite, cutoffs positive and betas non-negative.
[[nodiscard]] Result<void> validate(const OneEuroOptions& options);

/// Lag (s) added for a translation moving steadily at speed_mm_s.
[[nodiscard]] double filter_lag_s(const OneEuroOptions& options, double speed_mm_s);

class PoseFilter {
 public:
  explicit PoseFilter(const OneEuroOptions& options = {}) : options_(options) {}
  /// Filters one pose; the first pose (or one after reset, or a stamp not after the last) passes through.
  Rigid3 update(const Rigid3& T, Clock::time_point stamp);
  /// Forget the history (the tool was lost: its next pose must not be pulled towards an old one).
  void reset() { last_.reset(); }

 private:
  struct State {
    Rigid3 T;      ///< filtered
    Rigid3 T_raw;  ///< as measured: speeds come from successive measurements
    Eigen::Vector3d velocity_mm_s;
    Eigen::Vector3d angular_velocity_rad_s;
    Clock::time_point stamp;
  };
  OneEuroOptions options_;
  std::optional<State> last_;
};

}  // namespace ignav::tracking
