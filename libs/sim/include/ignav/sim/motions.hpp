// SPDX-License-Identifier: BSD-3-Clause
// Motions built from motions: one after another, looped, held until started, and a pointer that
// can be sent to rest its tip on a point (the demo's sessions and the virtual keyboard's touches).
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/sim/simulated_tracker.hpp"

namespace ignav::sim {

/// A motion held at its first pose until started, then played from its start (the demo's session
/// begins when someone is watching). Thread-safe.
class HeldMotion final : public Motion {
 public:
  explicit HeldMotion(std::shared_ptr<const Motion> inner) : inner_(std::move(inner)) {}
  [[nodiscard]] Rigid3 T_tracker_tool(double t_s) const override;
  [[nodiscard]] double duration_s() const override { return 1e9; }
  void start();

 private:
  std::shared_ptr<const Motion> inner_;
  mutable std::mutex mutex_;
  bool started_ = false;
  mutable std::optional<double> t0_;
};

/// The motion played again and again from its start (a tour that never ends).
[[nodiscard]] std::shared_ptr<const Motion> looped(std::shared_ptr<const Motion> motion);
/// Motions one after another; the last plays on (it should last for ever); none: the identity.
[[nodiscard]] std::shared_ptr<const Motion> sequence(std::vector<std::shared_ptr<const Motion>> parts);

/// A simulated pointer that can be sent, from the page, to rest its tip on a point for a while
/// (a hot spot of the virtual keyboard), then goes back to its own motion. Thread-safe.
class TouchableMotion final : public Motion {
 public:
  TouchableMotion(std::shared_ptr<const Motion> base, Eigen::Vector3d p_tool_tip) : base_(std::move(base)), tip_(std::move(p_tool_tip)) {}
  [[nodiscard]] Rigid3 T_tracker_tool(double t_s) const override;
  [[nodiscard]] double duration_s() const override { return base_->duration_s(); }
  /// From the next pose on, the tip rests on p_tracker for hold_s seconds.
  void touch(const Eigen::Vector3d& p_tracker, double hold_s);

 private:
  std::shared_ptr<const Motion> base_;
  Eigen::Vector3d tip_;
  mutable std::mutex mutex_;
  mutable std::optional<double> start_s_;  ///< set at the first pose after touch()
  std::optional<Eigen::Vector3d> target_;
  double hold_s_ = 0;
};

}  // namespace ignav::sim
