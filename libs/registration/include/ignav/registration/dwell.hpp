// SPDX-License-Identifier: BSD-3-Clause
// Holds of the pointer's tip: the one detector behind every hold-to-act in ignav. A fiducial touch
// in the navigation page, a virtual keyboard's key, and the landmarks found afterwards in a
// recorded tracing (`ignav register points --moving-recording`) all go through HoldDetector, with
// the same rules for stillness, dropouts and re-arming, on the session clock (ignav::Clock).
//
// Online, samples arrive one by one; when they have stayed within the radius for the hold time,
// their mean is captured once, and the detector waits for the tip to leave before it can fire
// again (a still tip does not fire twice). Meanwhile it keeps extending the hold it captured, so
// that offline the whole hold, from the tip coming to rest to its leaving, is one landmark.
#pragma once

#include <chrono>
#include <cstddef>
#include <deque>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"
#include "ignav/core/stamped.hpp"

namespace ignav::registration {

/// How a hold tells a camera's dropout from the pointer's absence.
namespace dropouts {
/// The pointer reported not seen for longer than this restarts a hold; a missed frame or two does not.
inline constexpr std::chrono::milliseconds kMaxGap{300};
/// No frame at all for this long (a stalled tracker) restarts it too. Shorter silences, without a
/// report of the pointer missing, are a slow tracker's frames and keep the hold.
inline constexpr std::chrono::milliseconds kMaxSilence{2000};
}  // namespace dropouts

struct HoldOptions {
  double radius_mm = 2.0;                   ///< every (smoothed) sample of a hold lies this close to its mean
  std::chrono::duration<double> hold{1.0};  ///< how long the tip must stay
  double rearm_mm = 5.0;                    ///< after a capture, move this far away before the next
  std::chrono::duration<double> max_gap{dropouts::kMaxGap};
  std::chrono::duration<double> max_silence{dropouts::kMaxSilence};
  /// The radius is tested on a moving average of the samples this recent (8 frames at 30 Hz). Over
  /// a time, not a number of frames: a loaded tracker's few frames then stand for themselves, and
  /// a tip on its way out is not averaged into looking still.
  std::chrono::duration<double> smoothing{0.25};
};

/// One hold of the tip. Its mean averages the raw samples that lie within the radius of the
/// smoothed hold (an odd noisy pose is left out).
struct Hold {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::size_t samples = 0;
  double rms_spread_mm = 0.0;  ///< of those samples about the mean (tremor, tracker noise)
  Clock::time_point start{};
  Clock::time_point end{};
};

class HoldDetector {
 public:
  /// keep_ended: keep each hold whole when it ends, for take_ended (offline landmark detection).
  explicit HoldDetector(HoldOptions options = {}, bool keep_ended = false) : options_(options), keep_ended_(keep_ended) {}
  /// A capture when this sample completes a hold (the samples of the hold so far). Non-finite
  /// samples restart the hold.
  std::optional<Hold> add(const Eigen::Vector3d& p, Clock::time_point t);
  /// The tracker's frame at t did not see the pointer.
  void unseen(Clock::time_point t);
  /// The tip was seen somewhere that cannot hold (off every key of a keyboard): the hold restarts,
  /// and a captured one counts as left.
  void away();
  /// How far the current hold has come (0..1); 0 while waiting for the tip to leave.
  [[nodiscard]] double progress() const;
  /// A hold was captured and the tip has not left it yet.
  [[nodiscard]] bool captured() const { return last_capture_.has_value(); }
  /// Forget the hold and the last capture (the next still tip fires).
  void reset();
  /// With keep_ended: the holds that have ended since the last call, whole: from the tip coming to rest (within the
  /// radius of the capture) to its last sample there. end_data: the samples are over, so a hold
  /// still going on ends too.
  [[nodiscard]] std::vector<Hold> take_ended(bool end_data = false);
  [[nodiscard]] const HoldOptions& options() const { return options_; }

 private:
  struct Sample {
    Clock::time_point t;
    Eigen::Vector3d p, smooth;
  };
  struct Extent {  ///< the captured hold as it goes on
    Hold hold;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double sum_sq = 0.0;
    void take(const Eigen::Vector3d& p, Clock::time_point t);
    [[nodiscard]] Hold finished() const;
  };
  void restart();
  void end_extent();
  HoldOptions options_;
  bool keep_ended_ = false;
  std::vector<Sample> window_;
  std::deque<Sample> shed_;  ///< samples dropped from the window's front lately: where a hold may have begun
  std::vector<std::pair<Clock::time_point, Eigen::Vector3d>> recent_;  ///< the raw samples within `smoothing`
  Clock::time_point last_{};
  bool unseen_since_last_ = false;  ///< a frame without the pointer came after the last sample
  std::optional<Eigen::Vector3d> last_capture_;
  std::optional<Extent> extent_;
  std::vector<Hold> ended_;
};

/// The holds in a recorded tip trajectory (positions with increasing timestamps in seconds), in
/// time order, none overlapping, each whole; found by a HoldDetector fed sample by sample.
/// invalid_argument for mismatched sizes, non-finite values, timestamps that go back, or a
/// non-positive radius or hold.
struct Dwell {
  Eigen::Vector3d mean_mm = Eigen::Vector3d::Zero();
  double start_s = 0.0;
  double end_s = 0.0;
  std::size_t samples = 0;
  double rms_spread_mm = 0.0;
};
[[nodiscard]] Result<std::vector<Dwell>> find_dwells(std::span<const Eigen::Vector3d> tip_mm, std::span<const double> t_s,
                                                     const HoldOptions& options = {});

}  // namespace ignav::registration
