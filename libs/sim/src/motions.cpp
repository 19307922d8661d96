// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/motions.hpp"

#include <algorithm>
#include <cmath>

namespace ignav::sim {
namespace {

/// Motions one after another; the last plays on (it should last for ever).
class SequenceMotion final : public Motion {
 public:
  explicit SequenceMotion(std::vector<std::shared_ptr<const Motion>> parts) : parts_(std::move(parts)) {}
  [[nodiscard]] Rigid3 T_tracker_tool(double t_s) const override {
    if (parts_.empty()) return Rigid3::Identity();
    for (std::size_t i = 0; i + 1 < parts_.size(); ++i) {
      if (t_s < parts_[i]->duration_s()) return parts_[i]->T_tracker_tool(t_s);
      t_s -= parts_[i]->duration_s();
    }
    return parts_.back()->T_tracker_tool(t_s);
  }
  [[nodiscard]] double duration_s() const override { return 1e9; }

 private:
  std::vector<std::shared_ptr<const Motion>> parts_;
};

/// A tour that starts again at its end.
class Looped final : public Motion {
 public:
  explicit Looped(std::shared_ptr<const Motion> inner) : inner_(std::move(inner)) {}
  [[nodiscard]] Rigid3 T_tracker_tool(double t_s) const override {
    const double d = inner_->duration_s();
    return inner_->T_tracker_tool(d > 0 ? std::fmod(std::max(0.0, t_s), d) : 0.0);
  }
  [[nodiscard]] double duration_s() const override { return 1e9; }

 private:
  std::shared_ptr<const Motion> inner_;
};

}  // namespace

Rigid3 HeldMotion::T_tracker_tool(double t_s) const {
  double t = 0;
  {
    std::lock_guard lock(mutex_);
    if (started_) {
      if (!t0_) t0_ = t_s;
      t = t_s - *t0_;
    }
  }
  return inner_->T_tracker_tool(t);
}

void HeldMotion::start() {
  std::lock_guard lock(mutex_);
  started_ = true;
}

Rigid3 TouchableMotion::T_tracker_tool(double t_s) const {
  Rigid3 T = base_->T_tracker_tool(t_s);
  std::lock_guard lock(mutex_);
  if (!target_) return T;
  if (!start_s_) start_s_ = t_s;
  if (t_s - *start_s_ > hold_s_) return T;
  // The pointer's own orientation at the start of the touch, its tip on the target.
  T.linear() = base_->T_tracker_tool(*start_s_).linear();
  T.translation() = *target_ - T.linear() * tip_;
  return T;
}

void TouchableMotion::touch(const Eigen::Vector3d& p_tracker, double hold_s) {
  std::lock_guard lock(mutex_);
  target_ = p_tracker;
  hold_s_ = hold_s;
  start_s_.reset();
}

std::shared_ptr<const Motion> looped(std::shared_ptr<const Motion> motion) { return std::make_shared<Looped>(std::move(motion)); }

std::shared_ptr<const Motion> sequence(std::vector<std::shared_ptr<const Motion>> parts) {
  return std::make_shared<SequenceMotion>(std::move(parts));
}

}  // namespace ignav::sim
