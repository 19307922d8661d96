// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/navigation/keyboard.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace ignav::navigation {

Result<VirtualKeyboard> VirtualKeyboard::create(std::vector<Hotspot> hotspots, std::chrono::duration<double> hold) {
  if (hotspots.empty()) return fail(Errc::invalid_argument, "a virtual keyboard needs at least one hot spot");
  if (!(hold.count() > 0)) return fail(Errc::invalid_argument, fmt::format("the hold time {} s must be positive", hold.count()));
  for (std::size_t i = 0; i < hotspots.size(); ++i) {
    const auto& h = hotspots[i];
    if (!(h.radius_mm > 0) || !std::isfinite(h.radius_mm))
      return fail(Errc::invalid_argument, fmt::format("hot spot '{}': radius {} mm must be positive", h.name, h.radius_mm));
    if (!h.p_panel.allFinite()) return fail(Errc::invalid_argument, fmt::format("hot spot '{}': its position is NaN or Inf", h.name));
    for (std::size_t j = 0; j < i; ++j) {
      const double gap = (h.p_panel - hotspots[j].p_panel).norm();
      if (gap < h.radius_mm + hotspots[j].radius_mm)
        return fail(Errc::invalid_argument, fmt::format("hot spots '{}' and '{}' overlap: {:.1f} mm apart, radii {:g} and {:g} mm", hotspots[j].name,
                                                        h.name, gap, hotspots[j].radius_mm, h.radius_mm));
    }
  }
  return VirtualKeyboard(std::move(hotspots), hold);
}

VirtualKeyboard::VirtualKeyboard(std::vector<Hotspot> hotspots, std::chrono::duration<double> hold)
    : hotspots_(std::move(hotspots)), hold_(registration::HoldOptions{.radius_mm = 1.0, .hold = hold, .rearm_mm = 1.0}) {}

std::optional<std::size_t> VirtualKeyboard::observe(const std::optional<Eigen::Vector3d>& p, Clock::time_point t) {
  seen_ = p && p->allFinite();
  if (!seen_) {
    hold_.unseen(t);
    return std::nullopt;  // a key that fired stays fired: nothing here says the tip left it
  }
  std::optional<std::size_t> under;
  for (std::size_t i = 0; i < hotspots_.size(); ++i)
    if ((*p - hotspots_[i].p_panel).norm() <= hotspots_[i].radius_mm) under = i;
  if (under != touching_) hold_.away();  // onto another key, or off them all: that hold is over
  touching_ = under;
  if (!under) return std::nullopt;
  // Every sample on a key is its centre, so the hold is the time on it; the detector's rules for
  // dropouts and for firing once apply as they do to a touch.
  if (!hold_.add(hotspots_[*under].p_panel, t)) return std::nullopt;
  return under;
}

KeyboardState VirtualKeyboard::state() const {
  if (!touching_ || !seen_) return {};  // a hidden tip is on no key, whatever it was last seen on
  return {touching_, hold_.captured() ? 1.0 : hold_.progress()};
}

Eigen::Vector3d tip_in_panel(const Rigid3& T_x_panel, const Rigid3& T_x_pointer, const Eigen::Vector3d& p_pointer_tip) {
  return T_x_panel.inverse() * (T_x_pointer * p_pointer_tip);
}

}  // namespace ignav::navigation
